"""Env throughput benchmarks (``robodraw bench``): steps per second on one core.

``env_steps_per_s_train``: robodraw/DrawTrain-v0 (192 px, no camera, oracle ink);
``env_steps_per_s_full``: robodraw/DrawFull-v0 (580 × 580, camera, markers + refinement once
per episode, then warp + binarise + assess every step), counted over whole episodes run to
their end (acceptance or the iteration budget): reset
(the full vision pipeline) amortised over the episode's steps. ``*_steps_only`` leave the
reset out; ``env_reset_s_*`` is the once-per-episode cost alone. Medians over episodes.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np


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


def run_benchmarks(quick: bool = False) -> dict[str, Any]:
    eps = 2 if quick else 5
    # every episode runs to its end (acceptance or the iteration budget, 10 by default), so
    # the reset is amortised over as many steps as a real episode has
    train, train_steps, train_reset = _steps_per_s("robodraw/DrawTrain-v0", eps, 1000)
    full, full_steps, full_reset = _steps_per_s("robodraw/DrawFull-v0", max(1, eps // 2), 1000)
    return {
        "env_steps_per_s_train": round(train, 1),
        "env_steps_per_s_train_steps_only": round(train_steps, 1),
        "env_reset_s_train": round(train_reset, 4),
        "env_steps_per_s_full": round(full, 2),
        "env_steps_per_s_full_steps_only": round(full_steps, 2),
        "env_reset_s_full": round(full_reset, 3),
    }
