"""Env throughput benchmarks (``robodraw bench``): steps per second on one core.

``env_steps_per_s_train``: robodraw/DrawTrain-v0 (192 px, no camera, oracle ink);
``env_steps_per_s_full``: robodraw/DrawFull-v0 (580 × 580, camera, markers + refinement once
per episode, then warp + binarise + assess every step), counted over whole episodes run to
their end (acceptance or the iteration budget): reset
(the full vision pipeline) amortised over the episode's steps. ``*_steps_only`` leave the
reset out; ``env_reset_s_*`` is the once-per-episode cost alone. Medians over episodes.

``assess_ms_thesis`` / ``assess_ms_faithful``: one assessment of the bundled pavilion (580 px)
without and with the per-stroke measures (lateral deviation, widths, free ends) that the
faithful task and the compare report use; medians of alternated runs in one process, and
their ratio (``assess_faithful_over_thesis``), which carries across machines.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from robodraw_core.records import Described, FigureSpec


def _steps_per_s(env_id: str, episodes: int, steps: int, seed: int = 0) -> tuple[float, float, float]:
    import gymnasium as gym

    import robodraw_env  # noqa: F401

    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    rates, whole, resets = [], [], []
    for k in range(episodes):
        t0 = time.perf_counter()
        env.reset(seed=seed + k)
        resets.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        n = 0
        for _ in range(steps):
            a = rng.uniform(-0.3, 0.3, env.action_space.shape).astype(np.float32)
            _, _, term, trunc, _ = env.step(a)
            n += 1
            if term or trunc:
                break
        dt = time.perf_counter() - t0
        rates.append(n / dt)
        whole.append(n / (dt + resets[-1]))
    env.close()
    return float(np.median(whole)), float(np.median(rates)), float(np.median(resets))


def _vec_steps_per_s(env_id: str, workers: int, steps: int, seed: int = 0) -> float:
    """Transitions per second of ``workers`` envs in subprocesses, resets included (after one
    warm-up step: the workers' imports and compiled kernels load once per process)."""
    import gymnasium as gym

    envs = gym.vector.AsyncVectorEnv(
        [lambda: gym.make(f"robodraw_env:{env_id}") for _ in range(workers)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    try:
        rng = np.random.default_rng(seed)
        envs.reset(seed=seed)
        shape = envs.single_action_space.shape
        envs.step(rng.uniform(-0.3, 0.3, (workers, *shape)).astype(np.float32))
        t0 = time.perf_counter()
        for _ in range(steps):
            envs.step(rng.uniform(-0.3, 0.3, (workers, *shape)).astype(np.float32))
        return workers * steps / (time.perf_counter() - t0)
    finally:
        envs.close()


def _assess_ms(repeats: int) -> tuple[float, float]:
    import cv2
    import gymnasium as gym

    import robodraw_env  # noqa: F401
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing
    from robodraw_env.vision.assess import AssessConfig, assess

    d = load_image_drawing(bundled_drawing_path("pavilion"))
    env = gym.make("robodraw/Draw-v0").unwrapped
    plan = env.plan_for(d)
    env.close()
    # an execution a little thin and off: every measure has work to do
    executed = np.roll(cv2.erode(d.ink.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0, 1, 0)
    cfgs = (AssessConfig(measure_strokes=False), AssessConfig(acceptance="faithful"))
    times: tuple[list[float], list[float]] = ([], [])
    assess(d.ink, executed, plan, cfgs[0])  # warm the per-target cache
    for _ in range(repeats):
        for k, cfg in enumerate(cfgs):
            t0 = time.perf_counter()
            assess(d.ink, executed, plan, cfg)
            times[k].append(time.perf_counter() - t0)
    return float(np.median(times[0])) * 1e3, float(np.median(times[1])) * 1e3


def run_benchmarks(quick: bool = False) -> dict[str, Any]:
    # every episode runs to its end (acceptance or the iteration budget, 10 by default), so
    # the reset is amortised over as many steps as a real episode has
    train, train_steps, train_reset = _steps_per_s("robodraw/DrawTrain-v0", _TRAIN_EPS[quick], 1000)
    full, full_steps, full_reset = _steps_per_s("robodraw/DrawFull-v0", _FULL_EPS[quick], 1000)
    vec2 = _vec_steps_per_s("robodraw/DrawFull-v0", 2, _VEC_STEPS[quick])
    thesis_ms, faithful_ms = _assess_ms(3 if quick else 9)
    return {
        "assess_ms_thesis": round(thesis_ms, 1),
        "assess_ms_faithful": round(faithful_ms, 1),
        "assess_faithful_over_thesis": round(faithful_ms / thesis_ms, 2),
        "env_steps_per_s_train": round(train, 1),
        "env_steps_per_s_train_steps_only": round(train_steps, 1),
        "env_reset_s_train": round(train_reset, 4),
        "env_steps_per_s_full": round(full, 2),
        "env_steps_per_s_full_steps_only": round(full_steps, 2),
        "env_reset_s_full": round(full_reset, 3),
        "env_full_over_train": round(full / train, 4),
        "env_steps_per_s_full_vec2": round(vec2, 2),
    }


_TRAIN_EPS, _FULL_EPS = (10, 2), (5, 1)  # episodes (full, quick): index by ``quick``
_VEC_STEPS = (40, 5)  # steps of the two-worker vector env (each: one transition per worker)
_RANDOM = "random actions, uniform in [-0.3, 0.3]; whole episodes, reset included"
FIGURES = Described(
    patterns=(
        ("env_steps_per_s_train", FigureSpec("median", "episodes", _TRAIN_EPS, "steps/s", "all",
                                             "robodraw/DrawTrain-v0, " + _RANDOM)),
        ("env_steps_per_s_full", FigureSpec("median", "episodes", _FULL_EPS, "steps/s", "all",
                                            "robodraw/DrawFull-v0, " + _RANDOM)),
        ("env_steps_per_s_full_vec2", FigureSpec(
            "rate", "steps", (2 * _VEC_STEPS[0], 2 * _VEC_STEPS[1]), "steps/s", "all",
            "robodraw/DrawFull-v0 in 2 worker processes (AsyncVectorEnv, resets in the step), "
            "transitions per second over a fixed run of steps, " + _RANDOM.split(";")[0])),
        ("env_steps_per_s_train_steps_only", FigureSpec("median", "episodes", _TRAIN_EPS, "steps/s",
                                                        "all", "steps alone, the reset left out")),
        ("env_steps_per_s_full_steps_only", FigureSpec("median", "episodes", _FULL_EPS, "steps/s",
                                                       "all", "steps alone, the reset left out")),
        ("env_reset_s_train", FigureSpec("median", "episodes", _TRAIN_EPS, "s", "all")),
        ("env_reset_s_full", FigureSpec("median", "episodes", _FULL_EPS, "s", "all")),
        ("env_full_over_train", FigureSpec("ratio", "episodes", _FULL_EPS, "x", "all",
                                           "DrawFull-v0's median rate over DrawTrain-v0's, same run")),
        ("assess_ms_*", FigureSpec("median", "repeats", (9, 3), "ms", None,
                                   "the bundled pavilion, alternated runs")),
        ("assess_faithful_over_thesis", FigureSpec("ratio", "repeats", (9, 3), "x")),
    ),
)
