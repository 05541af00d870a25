"""Profiles and plans for the hardware tests: a real pty emulator, short timeouts, tiny plans."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hardware.profile import HardwareProfile, SerialConfig
from planners.types import DrawingPlan, Stroke

PPM = 1.0 / 0.3


def profile_for(port: str, streaming: str = "ack") -> HardwareProfile:
    """The default (thesis platform) profile on ``port`` with sub-second timeouts."""
    s = SerialConfig(port=port, reply_timeout_s=1.0, connect_timeout_s=0.5,
                     streaming=streaming)  # type: ignore[arg-type]
    return replace(HardwareProfile(), serial=s)


def small_plan(z: float = -1.0, n_strokes: int = 3) -> DrawingPlan:
    """``n_strokes`` short zig-zags inside a 120 × 120 px (36 mm) drawing."""
    strokes = []
    for i in range(n_strokes):
        y = 20.0 + 35.0 * i
        pts = np.array([[10.0, y], [40.0, y + 15.0], [70.0, y], [100.0, y + 15.0]])
        strokes.append(Stroke(i, pts, z_mm=z, start_node=2 * i, end_node=2 * i + 1))
    return DrawingPlan((120, 120), PPM, strokes)
