"""A whole episode on the emulator: the bundled drawing, the shipped profile, real timing.

What ``robodraw bench --only hardware`` measures and ``tests/test_hardware_episode.py``
asserts: a ``max_iterations``-execution episode of a drawing through the env, the
:class:`~hardware.hardware_executor.HardwareExecutor` built from ``configs/hardware/example.yaml`` with
only the port changed, against :class:`~hardware.emulator.ProtocolEmulator` over a real pty
(grblHAL, 5 axes, a 100-block planner, motion timing scaled by ``time_scale``). The camera
is a folder camera showing the target ink, a little thinner, on the marked sheet (there is
no camera here; thinner, so the loop is not accepted early and runs every execution).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

EXAMPLE_PROFILE = Path(__file__).resolve().parents[1] / "configs" / "hardware" / "example.yaml"


def run_episode(drawing: str = "tiger", time_scale: float = 1.0, max_iterations: int = 3,
                planner_blocks: int = 100, seed: int = 0,
                policy: Callable[[Any], Any] | None = None) -> dict[str, Any]:
    """Run one episode; returns per-execution results and what the emulator saw.

    ``policy``: builds the corrector for the env (``agents.policy.make_policy``'s result has
    ``predict``); None sends zero corrections."""
    import cv2
    import gymnasium as gym

    import robodraw_env  # noqa: F401  (registers the env ids)
    from hardware.capture import FolderCamera
    from hardware.emulator import ProtocolEmulator
    from hardware.hardware_executor import HardwareExecutor
    from hardware.profile import load_profile
    from hardware.sheet import render_sheet
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    d = load_image_drawing(bundled_drawing_path(drawing) if not Path(drawing).exists() else drawing)
    prof = load_profile(EXAMPLE_PROFILE)
    results: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp, ProtocolEmulator(
            time_scale=time_scale, planner_blocks=planner_blocks) as emu:
        prof = replace(prof, serial=replace(prof.serial, port=emu.port))
        frames = Path(tmp)
        ex = HardwareExecutor(prof, camera=FolderCamera(frames, loop=True))
        env = gym.make("robodraw/Draw-v0", executor=ex, rectification="vision",
                       max_iterations=max_iterations)
        u = env.unwrapped
        layout = ex.layout_for(u.plan_for(d))
        # a thinner line than the target: not accepted, so the loop runs all its executions
        thin = cv2.erode(d.ink.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        cv2.imwrite(str(frames / "f000.png"), render_sheet(layout, ink=thin))
        t0 = time.perf_counter()
        corrector = policy(env) if policy is not None else None
        obs, info = env.reset(seed=seed, options={"drawing": d})
        results.append(_result(u.last_execution))
        actions: list[list[float]] = []
        terminated, truncated = bool(info.get("terminated")), bool(info.get("truncated"))
        while not (truncated or terminated):
            a = (np.zeros(env.action_space.shape, np.float32) if corrector is None
                 else np.asarray(corrector.predict(obs, deterministic=True), np.float32))
            actions.append([float(x) for x in a])
            obs, _, terminated, truncated, info = env.step(a)
            results.append(_result(u.last_execution))
        seconds = time.perf_counter() - t0
        env.close()
        m2_latency = []  # how long after receiving M2 its ok went out (the remaining motion)
        for t_in, line in emu.received_at:
            if line.startswith("M2"):
                t_ok = next((t for t, txt in emu.sent_at if t >= t_in and txt == "ok"), None)
                if t_ok is not None:
                    m2_latency.append(t_ok - t_in)
        return {"executions": results, "seconds": seconds, "reason": info.get("reason", ""),
                "actions": actions,
                "m2_ok_latency_s": m2_latency,
                "timeouts": sum(("timeout" in r["reason"]) or ("no reply" in r["reason"]) for r in results),
                "emulator_log": list(emu.log), "targets": list(emu.targets),
                "max_planned": emu.max_planned, "overflows": emu.overflows,
                "resets_in_motion": emu.resets_in_motion, "axes": emu.axes,
                "profile": prof}


def _result(execution: Any) -> dict[str, Any]:
    return {"aborted": execution.aborted, "reason": execution.reason,
            "lines_sent": execution.info.get("lines_sent"), "lines_total": execution.info.get("lines_total"),
            "final_state": execution.info.get("final_state"), "seconds": execution.info.get("seconds"),
            "time_limit_s": execution.info.get("time_limit_s")}
