"""Benchmarks of the hardware path (``robodraw bench --only hardware``).

Figures: ok-acknowledged streaming rate to the emulator over a real pty with motion time
switched off (the driver's own overhead: a real controller adds its planning and motion
time), the time to build and safety-check the program of a 30-stroke, 580 × 580 px plan
(medians over repeats), and one 3-execution episode of the bundled tiger with the shipped
example profile on the emulator at real grblHAL timing (``quick``: 20x faster), with the
number of executions completed, of timeouts, and how late the ``ok`` to ``M2`` came.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from robodraw_core.records import Described, FigureSpec
from robodraw_env.sim.bench import synthetic_plan


def run_benchmarks(quick: bool = False) -> dict[str, Any]:
    from hardware.driver import GrblDriver
    from hardware.emulator import ProtocolEmulator
    from hardware.profile import HardwareProfile
    from hardware.program import build_program
    from hardware.safety import SafetyEnvelope

    reps = 3 if quick else 7
    prof = HardwareProfile()
    env = SafetyEnvelope.from_profile(prof)
    plan = synthetic_plan(np.random.default_rng(0))
    start = (0.0, 0.0, 10.0, 0.0, 0.0)
    check_s = []
    for _ in range(reps):
        t0 = time.perf_counter()
        env.check_plan(plan, prof)
        prog = build_program(plan, prof, start)
        env.check_program(prog.lines)
        check_s.append(time.perf_counter() - t0)
    n_lines = 200 if quick else 1000
    lines = [f"G1 X{10 + (k % 100) * 0.5:.3f} Y{20 + (k % 37) * 0.25:.3f} Z-1 F1500" for k in range(n_lines)]
    rates: dict[str, list[float]] = {"ack": [], "buffered": []}
    for _ in range(reps):  # both modes interleaved in one process: same load for both
        for mode in ("ack", "buffered"):
            with ProtocolEmulator(time_scale=0.0) as emu, GrblDriver(emu.port, reply_timeout_s=2.0, connect_timeout_s=1.0,
                                                        envelope=env, mode=mode) as drv:  # type: ignore[arg-type]
                t0 = time.perf_counter()
                drv.stream(lines)
                rates[mode].append(n_lines / (time.perf_counter() - t0))
                if len([ln for ln in emu.log if ln.startswith("G1")]) != n_lines or emu.overflows:
                    raise RuntimeError(f"{mode} streaming lost lines: {len(emu.log)}/{n_lines}, "
                                       f"{emu.overflows} buffer overflows")
    ack, buf = statistics.median(rates["ack"]), statistics.median(rates["buffered"])
    from hardware.emulated_episode import run_episode

    scale = 0.05 if quick else 1.0
    ep = run_episode("tiger", time_scale=scale, max_iterations=3, planner_blocks=100)
    done = sum(not e["aborted"] and e["lines_sent"] == e["lines_total"] for e in ep["executions"])
    return {
        "hardware_tiger_episode_time_scale": scale,
        "hardware_tiger_episode_s": round(ep["seconds"], 1),
        "hardware_tiger_executions_complete": f"{done}/{len(ep['executions'])}",
        "hardware_tiger_timeouts": ep["timeouts"],
        "hardware_tiger_m2_ok_latency_s_median": round(statistics.median(ep["m2_ok_latency_s"]), 2),
        "hardware_program_lines_30_strokes": len(prog.lines),
        "hardware_build_and_check_ms_30_strokes": round(1000 * statistics.median(check_s), 2),
        "hardware_stream_lines_per_s_pty_ack": round(ack, 1),
        "hardware_stream_lines_per_s_pty_buffered": round(buf, 1),
        "hardware_buffered_over_ack": round(buf / ack, 2),
    }


FIGURES = Described(
    patterns=(
        ("hardware_tiger_episode_s", FigureSpec(
            "value", "episodes", 1, "", None, "wall s of 3 executions of the tiger, set by the "
            "emulator's real-time motion (not a CPU timing)")),
        ("hardware_tiger_executions_complete", FigureSpec("count", "executions", 3)),
        ("hardware_tiger_timeouts", FigureSpec("count", "executions", 3)),
        ("hardware_tiger_m2_ok_latency_s_median", FigureSpec(
            "median", "executions", 3, "", None,
            "s from M2 sent to its ok, emulated time (the motion still queued)")),
        ("hardware_program_lines_30_strokes", FigureSpec("value", "programs", 1)),
        ("hardware_build_and_check_ms_30_strokes", FigureSpec("median", "repeats", (7, 3), "ms")),
        ("hardware_stream_lines_per_s_*", FigureSpec("median", "repeats", (7, 3), "lines/s", None,
                                                     "over a real pseudo-terminal")),
        ("hardware_buffered_over_ack", FigureSpec("ratio", "repeats", (7, 3), "x")),
    ),
    info=("hardware_tiger_episode_time_scale",),
)
