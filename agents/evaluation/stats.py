"""Statistics of episode records, each written once: Wilson and bootstrap intervals, summaries,
quality-vs-executions curves.

An episode record (see :mod:`agents.evaluation.runner`) is a JSON-ready dict; these functions
read only its keys, so the reports (which read records back from JSON) use them too. Every
interval is seeded: two summaries of the same records are identical.
"""

from __future__ import annotations

import warnings
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

#: how summary CIs are made (recorded in every summary, so a reader can redo them)
CI_LEVEL = 0.95
CI_RESAMPLES = 2000
CI_SEED = 0
#: the normal quantile of a two-sided 95 % interval
Z_95 = 1.959964

#: summary figure → (per-episode key, statistic); "median_ok" is over accepted episodes only
SUMMARY_FIGURES: dict[str, tuple[str, str]] = {
    "success_rate": ("success", "mean"),
    "median_iterations": ("iterations", "median_ok"),
    "median_iterations_all": ("iterations", "median"),
    "mean_iterations": ("iterations", "mean"),
    "mean_final_iou": ("final_iou", "mean"),
    "mean_final_f1": ("final_f1", "mean"),
    "mean_final_f1_tolerant": ("final_f1_tolerant", "mean"),
    "faithful_rate": ("faithful", "mean"),
    "mean_width_error": ("width_error", "mean"),
    "mean_centreline_p95_mm": ("centreline_p95_mm", "mean"),
    "mean_centreline_mean_mm": ("centreline_mean_mm", "mean"),
    "mean_end_reached_fraction": ("end_reached_fraction", "mean"),
    "mean_end_over_mm": ("end_over_mm", "mean"),
    "mean_junction_fraction": ("junction_fraction", "mean"),
    "mean_end_fraction": ("end_fraction", "mean"),
    "mean_ink_outside": ("ink_outside", "mean"),
    "mean_return": ("return", "mean"),
}


def wilson_ci(k: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n: sensible at 0/n and n/n, unlike a bootstrap."""
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return float(max(0.0, c - h)), float(min(1.0, c + h))


def accepted(row: dict[str, Any]) -> bool:
    """Whether an episode record ended accepted (``success``, or ``terminated`` in older records)."""
    return bool(row.get("success", row.get("terminated")))


def figure_values(rows: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    """The per-episode values of ``key`` as floats, NaN where an episode has none."""
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], float)


def statistic(vals: np.ndarray, ok: np.ndarray, how: str, axis: int | None = None) -> Any:
    """``how`` (mean, median, median_ok) of ``vals`` along ``axis`` (NaN = missing); NaN where
    nothing is left."""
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
    stats = statistic(vals[idx], ok[idx], how, axis=1)
    stats = stats[np.isfinite(stats)]
    if len(stats) < resamples // 2:
        return None
    lo, hi = np.quantile(stats, [(1 - level) / 2, 1 - (1 - level) / 2])
    return float(lo), float(hi)


def row_statistic(rows: Sequence[dict[str, Any]], spec: str) -> float | None:
    """``spec`` = ``"key:how"`` of the episode records (None where no episode has a value)."""
    key, how = spec.split(":")
    ok = np.array([accepted(r) for r in rows], bool)
    v = statistic(figure_values(rows, key), ok, how) if len(rows) else np.nan
    return float(v) if np.isfinite(v) else None


def bootstrap_ci(rows: Sequence[dict[str, Any]], spec: str, level: float = CI_LEVEL,
                 n: int = CI_RESAMPLES, seed: int = CI_SEED) -> tuple[float, float] | None:
    """:func:`bootstrap_interval` of ``spec`` = ``"key:how"`` over episode records."""
    key, how = spec.split(":")
    ok = np.array([accepted(r) for r in rows], bool)
    return bootstrap_interval(figure_values(rows, key), ok, how, level, n, seed)


def summarize(rows: list[dict[str, Any]], policy_name: str = "", ci_seed: int = CI_SEED,
              resamples: int = CI_RESAMPLES) -> dict[str, Any]:
    """Point estimates of :data:`SUMMARY_FIGURES`, their 95 % CIs (``ci``), the end reasons.

    ``success_rate``, ``median_iterations`` (over accepted episodes), ``mean_final_iou`` … are
    plain numbers; ``ci[figure]`` is ``[low, high]`` or None (too few episodes).
    """
    ok = np.array([accepted(r) for r in rows], bool)
    out: dict[str, Any] = {"policy": policy_name, "episodes": len(rows)}
    ci: dict[str, list[float] | None] = {}
    for name, (key, how) in SUMMARY_FIGURES.items():
        vals = ok.astype(float) if key == "success" else figure_values(rows, key)
        v = statistic(vals, ok, how) if len(rows) else np.nan
        out[name] = float(v) if np.isfinite(v) else None
        if out[name] is None:
            ci[name] = None
        elif name == "success_rate":
            ci[name] = list(wilson_ci(int(ok.sum()), len(rows)))
        else:
            b = bootstrap_interval(vals, ok, how, resamples=resamples, seed=ci_seed)
            ci[name] = None if b is None else list(b)
    if not rows:
        out["success_rate"] = 0.0  # no episode, no success
    out["ci"] = ci
    out["ci_method"] = {"level": CI_LEVEL, "success_rate": "wilson", "others": "percentile bootstrap",
                        "resamples": resamples, "seed": ci_seed}
    out["reasons"] = dict(sorted(Counter(str(r.get("reason", "")) for r in rows).items()))
    if any("unfixable" in r for r in rows):
        out["episodes_with_unfixable"] = sum(bool(r.get("unfixable")) for r in rows)
    out["per_episode"] = [{k: v for k, v in r.items() if k != "per_iteration"} for r in rows]
    return out


def _iteration_value(r: dict[str, Any], metric: str) -> float | None:
    if metric == "junction_fraction":  # comparable across drawings, unlike a count
        t = r.get("junctions_total")
        c = r.get("junctions_connected")
        return None if c is None or t is None else (float(c) / t if t else 1.0)
    return None if r.get(metric) is None else float(r[metric])


def quality_curve(eps: Sequence[dict[str, Any]], metric: str = "iou", level: float = CI_LEVEL
                  ) -> tuple[list[int], list[float], list[float], list[float]] | None:
    """Mean ``metric`` after k = 1… executions over episodes, with a seeded bootstrap CI band:
    (k, mean, low, high), or None when no episode has a per-iteration record.

    An episode that stopped before k (accepted, or aborted) keeps its last value: the drawing
    it handed over does not change.
    """
    curves = []
    for e in eps:
        pi = e.get("per_iteration")
        if pi:
            curves.append([v for v in (_iteration_value(r, metric) for r in pi) if v is not None])
    curves = [c for c in curves if c]
    if not curves:
        return None
    n = max(len(c) for c in curves)
    m = np.array([c + [c[-1]] * (n - len(c)) for c in curves])
    xs = list(range(1, n + 1))
    mean = m.mean(0)
    if len(curves) >= 2:
        rng = np.random.default_rng(CI_SEED)
        boots = m[rng.integers(0, len(m), size=(CI_RESAMPLES, len(m)))].mean(1)
        lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2], axis=0)
    else:
        lo = hi = mean
    return xs, mean.tolist(), lo.tolist(), hi.tolist()


#: the paired differences :func:`paired_difference` reports: name → (per-episode key, how)
PAIRED_FIGURES: dict[str, tuple[str, str]] = {
    "success_rate": ("success", "mean"),
    "mean_iterations": ("iterations", "mean"),
    "median_iterations_all": ("iterations", "median"),
    "mean_final_f1": ("final_f1", "mean"),
    "faithful_rate": ("faithful", "mean"),
}


def paired_difference(a: Sequence[dict[str, Any]], b: Sequence[dict[str, Any]], figure: str,
                      level: float = CI_LEVEL, resamples: int = CI_RESAMPLES,
                      seed: int = CI_SEED) -> dict[str, Any] | None:
    """``figure`` of ``a`` minus that of ``b`` on the same episodes (matched by ``seed``),
    with a paired percentile bootstrap CI: the episodes are resampled together, so what the
    two policies share (the drawing, brush and paper of a seed) cancels.

    None when the two share fewer than 2 episodes or neither has the figure."""
    key, how = PAIRED_FIGURES[figure]
    by_seed = {r.get("seed"): r for r in b}
    pairs = [(r, by_seed[r.get("seed")]) for r in a if r.get("seed") in by_seed]
    if len(pairs) < 2:
        return None

    def vals(rows: list[dict[str, Any]]) -> np.ndarray:
        if key == "success":
            return np.array([float(accepted(r)) for r in rows])
        return figure_values(rows, key)

    va, vb = vals([p[0] for p in pairs]), vals([p[1] for p in pairs])
    if not (np.isfinite(va).any() and np.isfinite(vb).any()):
        return None
    ok = np.ones(len(pairs), bool)
    diff = float(statistic(va, ok, how) - statistic(vb, ok, how))
    idx = np.random.default_rng(seed).integers(0, len(pairs), size=(resamples, len(pairs)))
    boots = statistic(va[idx], ok[idx], how, axis=1) - statistic(vb[idx], ok[idx], how, axis=1)
    boots = boots[np.isfinite(boots)]
    lo, hi = np.quantile(boots, [(1 - level) / 2, 1 - (1 - level) / 2])
    return {"difference": diff, "ci": [float(lo), float(hi)], "episodes": len(pairs),
            "excludes_zero": bool(lo > 0 or hi < 0), "statistic": how}
