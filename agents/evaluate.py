"""Episodes of a policy on a set of drawings: success rate, executions to acceptance, final IoU."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from agents.policy import Policy
from planners.types import Drawing


def run_episode(env: Any, policy: Policy, seed: int, drawing: Drawing | None = None,
                on_step: Callable[[int, dict[str, np.ndarray], dict[str, Any]], None] | None = None
                ) -> dict[str, Any]:
    """One episode; ``on_step(execution_index, obs, info)`` is called after every execution."""
    policy.reset()
    obs, info = env.reset(seed=seed, options={"drawing": drawing} if drawing is not None else None)
    if on_step:
        on_step(info["executions"], obs, info)
    per_iter = [_figures(info, 0.0)]
    terminated = truncated = False
    total = 0.0
    reason = ""
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True))
        total += reward
        per_iter.append(_figures(info, reward))
        reason = info.get("reason", "")
        if on_step:
            on_step(info["executions"], obs, info)
    return {
        "seed": seed,
        "iterations": info["executions"],
        "terminated": bool(terminated),
        "reason": reason,
        "final_iou": info["iou"],
        "final_f1": info["f1"],
        "thickness_ratio": info["thickness_ratio"],
        "junctions_connected": info["junctions_connected"],
        "junctions_total": info["junctions_total"],
        "ends_covered": info["ends_covered"],
        "ends_total": info["ends_total"],
        "z_mm": info["z_mm"],
        "return": total,
        "per_iteration": per_iter,
    }


def _figures(info: dict[str, Any], reward: float) -> dict[str, Any]:
    return {k: info[k] for k in ("executions", "z_mm", "iou", "f1", "thickness_ratio",
                                 "junctions_connected", "junctions_total", "ends_covered",
                                 "ends_total", "accepted")} | {"reward": reward}


def evaluate(env: Any, policy: Policy, episodes: int, seed: int = 0,
             drawings: Sequence[Drawing] | None = None, progress: bool = False,
             policy_name: str = "") -> dict[str, Any]:
    """``episodes`` seeded episodes (seed, seed+1, …); drawings cycle if given, else the corpus."""
    rows = []
    it = range(episodes)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"evaluate {policy_name}", unit="episode", file=__import__("sys").stderr)
    for k in it:
        d = drawings[k % len(drawings)] if drawings else None
        rows.append(run_episode(env, policy, seed + k, d))
    return summarize(rows, policy_name)


def summarize(rows: list[dict[str, Any]], policy_name: str = "") -> dict[str, Any]:
    ok = [r for r in rows if r["terminated"]]
    return {
        "policy": policy_name,
        "episodes": len(rows),
        "success_rate": len(ok) / len(rows) if rows else 0.0,
        "median_iterations": float(np.median([r["iterations"] for r in ok])) if ok else None,
        "median_iterations_all": float(np.median([r["iterations"] for r in rows])) if rows else None,
        "mean_final_iou": float(np.mean([r["final_iou"] for r in rows])) if rows else None,
        "mean_final_f1": float(np.mean([r["final_f1"] for r in rows])) if rows else None,
        "per_episode": [{k: v for k, v in r.items() if k != "per_iteration"} for r in rows],
    }
