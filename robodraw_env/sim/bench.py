"""Benchmarks of the sim executor: one execution of a 30-stroke 580×580 drawing.

``sim_execute_ms`` is the fast surrogate's brush + ink + camera (target ≤ 50 ms);
``sim_execute_train_ms`` the training configuration (no camera); ``sim_pavilion_tuft_ms`` the
tuft on the bundled pavilion with the camera (target ≤ 300 ms), stepped by the default
compiled engine, beside the same tuft stepped by pymunk (``sim_pavilion_tuft_pymunk_ms``, the
same ink bit for bit) and the surrogate on the same plan, and their ratios; medians over
repeats, after a warm-up run (caches).
``*_cpu_ms`` are the same in process CPU time, which other jobs on a shared machine inflate
less than wall time.
"""

from __future__ import annotations

import time

import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_core.records import Described, FigureSpec


def synthetic_plan(rng: np.random.Generator, n: int = 30, size: int = 580,
                   z_mm: float = -1.2) -> DrawingPlan:
    """``n`` gently curved strokes of 40–200 px (12–60 mm) in a ``size``² image at 0.3 mm/px."""
    strokes = []
    for i in range(n):
        p0 = rng.uniform(40, size - 40, 2)
        ang = rng.uniform(0, 2 * np.pi)
        length = rng.uniform(40, 200)
        t = np.linspace(0, 1, int(length))[:, None]
        d = np.array([np.cos(ang), np.sin(ang)])
        nrm = np.array([-d[1], d[0]])
        pts = p0 + t * length * d + t * (1 - t) * length * rng.uniform(-0.3, 0.3) * nrm
        strokes.append(Stroke(i, np.clip(pts, 0, size - 1), z_mm=z_mm))
    return DrawingPlan((size, size), 1.0 / 0.3, strokes)


def _median_ms(fn, repeats: int, clock=time.perf_counter) -> float:  # noqa: ANN001
    """Median milliseconds of ``fn()`` after one warm-up call (fills the episode caches)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return float(np.median(times) * 1e3)


def run_benchmarks(quick: bool = False) -> dict[str, float]:
    from robodraw_env.sim import SimConfig, SimExecutor, training_config
    from robodraw_env.sim.brush import BrushParams, simulate_fast, simulate_pymunk
    from robodraw_env.sim.config import BrushConfig

    reps = 3 if quick else 15
    plan = synthetic_plan(np.random.default_rng(0))
    out: dict[str, float] = {}
    from dataclasses import replace

    fast_cam = SimConfig(brush=replace(BrushConfig(), engine="fast"))
    for name, cfg in (("sim_execute_ms", fast_cam),
                      ("sim_execute_train_ms", training_config())):
        ex = SimExecutor(cfg)
        ex.reset(np.random.default_rng(1))
        rng = np.random.default_rng(2)
        parts: list[dict[str, float]] = []

        def once(ex: SimExecutor = ex, rng: np.random.Generator = rng,
                 parts: list[dict[str, float]] = parts) -> None:
            parts.append(ex.execute(plan, rng).info["seconds"])

        out[name] = round(_median_ms(once, reps), 2)
        # CPU time of this process: robust to other jobs on a shared machine
        out[name.replace("_ms", "_cpu_ms")] = round(_median_ms(once, reps, time.process_time), 2)
        if name == "sim_execute_ms":
            for k in ("dynamics", "ink", "camera"):
                out[f"sim_{k}_ms"] = round(float(np.median([p[k] for p in parts[1:]])) * 1e3, 2)
    # the bundled pavilion, camera included: the pymunk tuft (camera envs' default) against
    # the fast surrogate, same plan, same process
    from planners import plan_drawing
    from robodraw_env.corners import split_hairpins
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    # the env's preliminary scheme for the pavilion (``RoboDrawEnv.plan_for``)
    pav = split_hairpins(plan_drawing(load_image_drawing(bundled_drawing_path("pavilion")),
                                      order="best", allow_reverse=True,
                                      rng=np.random.default_rng(0)))
    pav.z_offset_mm = -1.2
    import os

    for name, cfg, engine in (("sim_pavilion_tuft_ms", SimConfig(), "auto"),
                              ("sim_pavilion_tuft_pymunk_ms", SimConfig(), "pymunk"),
                              ("sim_pavilion_fast_ms", fast_cam, "auto")):
        before = os.environ.get("ROBODRAW_TUFT_ENGINE")
        os.environ["ROBODRAW_TUFT_ENGINE"] = engine
        try:
            ex = SimExecutor(cfg)
            ex.reset(np.random.default_rng(1))
            rng = np.random.default_rng(2)
            out[name] = round(_median_ms(lambda ex=ex, rng=rng: ex.execute(pav, rng),
                                         max(3, reps // 3)), 1)
            out[name.replace("_ms", "_cpu_ms")] = round(_median_ms(
                lambda ex=ex, rng=rng: ex.execute(pav, rng), max(3, reps // 3), time.process_time), 1)
        finally:
            if before is None:
                os.environ.pop("ROBODRAW_TUFT_ENGINE", None)
            else:
                os.environ["ROBODRAW_TUFT_ENGINE"] = before
    out["sim_pavilion_tuft_over_fast"] = round(out["sim_pavilion_tuft_cpu_ms"]
                                               / max(out["sim_pavilion_fast_cpu_ms"], 1e-9), 1)
    out["sim_pavilion_pymunk_over_compiled"] = round(
        out["sim_pavilion_tuft_pymunk_cpu_ms"] / max(out["sim_pavilion_tuft_cpu_ms"], 1e-9), 1)
    # the one-body pymunk reference engine vs the vectorised one, same single stroke
    p = BrushParams.from_config(BrushConfig())
    hold = [np.stack([np.arange(0, 30, 0.3), np.zeros(100)], axis=1)]
    depth = [np.full(100, 1.0)]
    dt = 0.3 / p.feed_mm_s
    t_fast = _median_ms(lambda: simulate_fast(hold, depth, p, dt, 10), reps)
    t_pm = _median_ms(lambda: simulate_pymunk(hold, depth, p, dt, 10), 1 if quick else 3)
    out["sim_pymunk_stroke_ms"] = round(t_pm, 2)
    out["sim_fast_stroke_ms"] = round(t_fast, 3)
    return out


_R, _P = (15, 3), (5, 3)  # repeats: 30 strokes, the pavilion (full, quick)
FIGURES = Described(
    patterns=(
        ("sim_execute_ms", FigureSpec("median", "repeats", _R, "ms", None,
                                      "30 strokes, 580 px, fast surrogate + ink + camera")),
        ("sim_execute_cpu_ms", FigureSpec("median", "repeats", _R, "ms", None, "process CPU time")),
        ("sim_execute_train_ms", FigureSpec("median", "repeats", _R, "ms", None,
                                            "the training configuration: no camera")),
        ("sim_execute_train_cpu_ms", FigureSpec("median", "repeats", _R, "ms", None, "process CPU time")),
        ("sim_pymunk_stroke_ms", FigureSpec("median", "repeats", (3, 1), "ms", None,
                                            "one stroke, the one-body pymunk reference engine")),
        ("sim_fast_stroke_ms", FigureSpec("median", "repeats", _R, "ms", None,
                                          "one stroke, the vectorised engine")),
        ("sim_pavilion_*_cpu_ms", FigureSpec("median", "repeats", _P, "ms", None, "process CPU time")),
        ("sim_pavilion_*_ms", FigureSpec("median", "repeats", _P, "ms", None,
                                         "the bundled pavilion, camera included")),
        ("sim_pavilion_tuft_over_fast", FigureSpec("ratio", "repeats", _P, "x", None,
                                                   "CPU time, the tuft over the surrogate, same plan")),
        ("sim_pavilion_pymunk_over_compiled", FigureSpec(
            "ratio", "repeats", _P, "x", None,
            "CPU time, the tuft stepped by pymunk over the compiled engine, same plan and ink")),
        ("sim_*_ms", FigureSpec("median", "repeats", _R, "ms", None,
                                "part of sim_execute_ms (both clocks' runs)")),
    ),
)
