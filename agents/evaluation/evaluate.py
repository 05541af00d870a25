"""Seeded episodes of one policy on a set of drawings → a summary with 95 % CIs.

Each episode is :func:`agents.evaluation.runner.run_episode`; the summary is
:func:`agents.evaluation.stats.summarize`: Wilson's score interval for the success rate, a
percentile bootstrap over episodes for every other figure.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from agents.evaluation.runner import run_episode
from agents.evaluation.stats import summarize
from agents.policy import Policy
from planners.types import Drawing


def evaluate(env: Any, policy: Policy, episodes: int, seed: int = 0,
             drawings: Sequence[Drawing] | None = None, progress: bool = False,
             policy_name: str = "") -> dict[str, Any]:
    """``episodes`` seeded episodes (seed, seed+1, …); drawings cycle if given, else the corpus."""
    rows = []
    it = range(episodes)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"evaluate {policy_name}", unit="episode", file=sys.stderr)
    for k in it:
        d = drawings[k % len(drawings)] if drawings else None
        rows.append(run_episode(env, policy, seed + k, d))
    return summarize(rows, policy_name)
