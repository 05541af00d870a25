"""Profiles, plans and emulators for the hardware tests: a real pty, short timeouts, tiny plans."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from hardware.emulator import ProtocolEmulator
from hardware.profile import HardwareProfile, SerialConfig
from planners.types import DrawingPlan, Stroke

PPM = 1.0 / 0.3
FAST = 0.02
"""Emulator time scale of the tests: motion runs 50x faster than on the machine."""
HANDSHAKE = ("", "$I", "$#", "$G", "$$")


def profile_for(port: str, streaming: str = "ack", **serial: Any) -> HardwareProfile:
    """The default (thesis platform) profile on ``port`` with sub-second timeouts."""
    serial = {"reply_timeout_s": 1.0, "connect_timeout_s": 0.5, **serial}
    s = SerialConfig(port=port, streaming=streaming, **serial)  # type: ignore[arg-type]
    return replace(HardwareProfile(), serial=s)


def emulator(**kw: Any) -> ProtocolEmulator:
    """An emulator at the tests' time scale (pass ``time_scale`` to override)."""
    kw.setdefault("time_scale", FAST)
    return ProtocolEmulator(**kw)


def program_log(emu: ProtocolEmulator) -> list[str]:
    """What the emulator received, without the connect handshake's queries."""
    return [ln for ln in emu.log if ln not in HANDSHAKE]


def small_plan(z: float = -1.0, n_strokes: int = 3, rotation: float | None = None) -> DrawingPlan:
    """``n_strokes`` short zig-zags inside a 120 × 120 px (36 mm) drawing; ``rotation``: a
    brush rotation (deg, axis A) on every point."""
    strokes = []
    for i in range(n_strokes):
        y = 20.0 + 35.0 * i
        pts = np.array([[10.0, y], [40.0, y + 15.0], [70.0, y], [100.0, y + 15.0]])
        rot = None if rotation is None else np.full(len(pts), rotation)
        strokes.append(Stroke(i, pts, z_mm=z, start_node=2 * i, end_node=2 * i + 1, rotation_deg=rot))
    return DrawingPlan((120, 120), PPM, strokes)
