"""Episodes of a policy on a set of drawings: per-episode metrics and summaries with 95 % CIs.

An episode record says how many executions it took, whether it was accepted (and the env's
``reason``), its final F1 / IoU, the fraction of junctions connected and ends covered, and the
ink drawn outside the target (overshoot). A summary reduces the records to point estimates,
each with a seeded 95 % confidence interval: Wilson's score interval for the success rate, a
percentile bootstrap over episodes for every other figure, so two summaries of the same
records are identical.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from agents.policy import Policy
from planners.types import Drawing

#: how summary CIs are made (recorded in every summary, so a reader can redo them)
CI_LEVEL = 0.95
CI_RESAMPLES = 2000
CI_SEED = 0

#: summary figure → (per-episode key, statistic); "median_ok" is over accepted episodes only
SUMMARY_FIGURES: dict[str, tuple[str, str]] = {
    "success_rate": ("success", "mean"),
    "median_iterations": ("iterations", "median_ok"),
    "median_iterations_all": ("iterations", "median"),
    "mean_iterations": ("iterations", "mean"),
    "mean_final_iou": ("final_iou", "mean"),
    "mean_final_f1": ("final_f1", "mean"),
    "mean_junction_fraction": ("junction_fraction", "mean"),
    "mean_end_fraction": ("end_fraction", "mean"),
    "mean_ink_outside": ("ink_outside", "mean"),
    "mean_return": ("return", "mean"),
}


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
    reason = str(info.get("reason", ""))
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy.predict(obs, deterministic=True))
        total += reward
        per_iter.append(_figures(info, reward))
        reason = str(info.get("reason", ""))
        if on_step:
            on_step(info["executions"], obs, info)
    success = bool(terminated)
    row = {
        "seed": seed,
        "iterations": info["executions"],
        "terminated": success,
        "success": success,
        # None, not the budget, when never accepted: a failure is not a fast success
        "executions_to_acceptance": info["executions"] if success else None,
        "reason": reason,
        "final_iou": info["iou"],
        "final_f1": info["f1"],
        "thickness_ratio": info["thickness_ratio"],
        "junctions_connected": info["junctions_connected"],
        "junctions_total": info["junctions_total"],
        "junction_fraction": _fraction(info["junctions_connected"], info["junctions_total"]),
        "ends_covered": info["ends_covered"],
        "ends_total": info["ends_total"],
        "end_fraction": _fraction(info["ends_covered"], info["ends_total"]),
        "ink_outside": _float_or_none(info.get("ink_outside")),
        "z_mm": info["z_mm"],
        "return": total,
        "per_iteration": per_iter,
    }
    if "unfixable" in info:
        row["unfixable"] = jsonable(info["unfixable"])
    return row


def _fraction(k: int, n: int) -> float:
    """k of n; a drawing without such nodes has them all (as the env's quality counts it)."""
    return float(k) / n if n else 1.0


def _float_or_none(x: Any) -> float | None:
    return None if x is None else float(x)


def _figures(info: dict[str, Any], reward: float) -> dict[str, Any]:
    out = {k: info[k] for k in ("executions", "z_mm", "iou", "f1", "thickness_ratio",
                                "junctions_connected", "junctions_total", "ends_covered",
                                "ends_total", "accepted")}
    if "ink_outside" in info:
        out["ink_outside"] = float(info["ink_outside"])
    return out | {"reward": reward}


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars / arrays and tuples turned into JSON types."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x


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


def figure_values(rows: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    """The per-episode values of ``key`` as floats, NaN where an episode has none."""
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], float)


def _statistic(vals: np.ndarray, ok: np.ndarray, how: str, axis: int | None = None) -> Any:
    """``how`` of ``vals`` along ``axis`` (NaN = missing); NaN where nothing is left."""
    import warnings

    if how == "median_ok":
        vals = np.where(ok, vals, np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN resample is a NaN, not noise
        return np.nanmedian(vals, axis=axis) if how.startswith("median") else np.nanmean(vals, axis=axis)


def bootstrap_interval(vals: np.ndarray, ok: np.ndarray, how: str, level: float = CI_LEVEL,
                       resamples: int = CI_RESAMPLES, seed: int = CI_SEED) -> tuple[float, float] | None:
    """Percentile bootstrap CI of ``how`` over episodes (resampled whole, seeded).

    None with fewer than 2 episodes, or when more than half the resamples have no value
    (e.g. a median over accepted episodes when almost none was accepted).
    """
    n = len(vals)
    if n < 2:
        return None
    idx = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    stats = _statistic(vals[idx], ok[idx], how, axis=1)
    stats = stats[np.isfinite(stats)]
    if len(stats) < resamples // 2:
        return None
    lo, hi = np.quantile(stats, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


def summarize(rows: list[dict[str, Any]], policy_name: str = "", ci_seed: int = CI_SEED,
              resamples: int = CI_RESAMPLES) -> dict[str, Any]:
    """Point estimates of :data:`SUMMARY_FIGURES`, their 95 % CIs (``ci``), the end reasons.

    ``success_rate``, ``median_iterations`` (over accepted episodes), ``mean_final_iou`` … are
    plain numbers as before; ``ci[figure]`` is ``[low, high]`` or None (too few episodes).
    """
    from agents.report_compare import wilson_ci

    ok = np.array([bool(r.get("success", r.get("terminated"))) for r in rows], bool)
    out: dict[str, Any] = {"policy": policy_name, "episodes": len(rows)}
    ci: dict[str, list[float] | None] = {}
    for name, (key, how) in SUMMARY_FIGURES.items():
        vals = ok.astype(float) if key == "success" else figure_values(rows, key)
        v = _statistic(vals, ok, how) if len(rows) else np.nan
        out[name] = float(v) if np.isfinite(v) else None
        if out[name] is None:
            ci[name] = None
        elif name == "success_rate":
            ci[name] = list(wilson_ci(int(ok.sum()), len(rows)))
        else:
            b = bootstrap_interval(vals, ok, how, resamples=resamples, seed=ci_seed)
            ci[name] = None if b is None else list(b)
    if not rows:
        out["success_rate"] = 0.0  # as before: no episode, no success
    out["ci"] = ci
    out["ci_method"] = {"level": CI_LEVEL, "success_rate": "wilson", "others": "percentile bootstrap",
                        "resamples": resamples, "seed": ci_seed}
    out["reasons"] = dict(sorted(Counter(str(r.get("reason", "")) for r in rows).items()))
    if any("unfixable" in r for r in rows):
        out["episodes_with_unfixable"] = sum(bool(r.get("unfixable")) for r in rows)
    out["per_episode"] = [{k: v for k, v in r.items() if k != "per_iteration"} for r in rows]
    return out
