"""The brush twin's sim test: how many real executions does pre-compensation save?

The "real" brush is the simulator's, drawn from the test split of brushes and papers (with the
per-episode randomisation on top: lean direction, stiffness, friction, …), on uneven paper,
photographed by the camera. Four ways to start, on the same seeds:

- ``none``: no pre-compensation (the corrector starts on the robot; a calibrated start
  spends a real calibration sheet);
- ``mean``: the corrector rehearses on the library's mean brush (train split);
- ``fitted``: on a tuft fitted to this brush's calibration sheet, as the camera sees it
  (``twin: fit``: one sheet drawn, rectified, measured, fitted by CMA-ES);
- ``true``: on a twin with the real brush's true parameters (flat paper): the bound.

For the fitted twins it also measures what the issue asks of the fit: the twin's width and
end offset vs z against the true brush's, over the calibrated depths, on flat paper.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from agents.evaluation.stats import bootstrap_interval, paired_difference, summarize, wilson_ci

SCHEMA = "robodraw.twin_compare/1"
CONDITIONS = ("none", "mean", "fitted", "true")
TWIN_OF = {"mean": "mean", "fitted": "fit", "true": "true"}


def _env(env_id: str, condition: str, precompensate: int, kwargs: dict[str, Any]) -> Any:
    import gymnasium as gym

    import robodraw_env  # noqa: F401  (registers the ids)

    kw = dict(kwargs)
    if condition != "none":
        kw.update(precompensate=precompensate, twin=TWIN_OF[condition])
    return gym.make(env_id, **kw)


def fit_errors(env: Any) -> dict[str, Any] | None:
    """The episode's fitted twin against the true brush: median |Δ| over the calibrated
    depths of width and end offset vs z (straight strokes, flat paper)."""
    from robodraw_env.sim.tuft_fit import predicted_curves

    base = env.unwrapped
    reh = base._rehearsal
    if reh is None or getattr(reh.twin, "name", "") != "fitted":
        return None
    true = predicted_curves(base.executor.episode.brush)
    fit = predicted_curves(reh.twin.brush)
    d_w = np.abs(fit["width_mm"] - true["width_mm"])
    d_o = np.abs(fit["end_offset_mm"] - true["end_offset_mm"])
    return {"width_mm": float(np.nanmedian(d_w)), "end_offset_mm": float(np.nanmedian(d_o)),
            "width_max_mm": float(np.nanmax(d_w)), "end_offset_max_mm": float(np.nanmax(d_o)),
            "seconds": float(reh.twin.fit["seconds"]) if reh.twin.fit else None,
            "brush": base.executor.episode.brush_name, "paper": base.executor.episode.paper_name}


def run_condition(env_id: str, policy: str, condition: str, seeds: Sequence[int],
                  precompensate: int, kwargs: dict[str, Any],
                  progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    from agents.evaluation.runner import run_episode
    from agents.policy import make_policy

    env = _env(env_id, condition, precompensate, kwargs)
    pol = make_policy(policy, env)
    rows = []
    for s in seeds:
        t0 = time.perf_counter()
        row = run_episode(env, pol, int(s))
        row.pop("per_iteration", None)
        row["condition"] = condition
        row["seconds"] = round(time.perf_counter() - t0, 1)
        if condition == "fitted":
            row["fit_errors"] = fit_errors(env)
        if isinstance(row.get("twin"), dict):  # keep the record small: the fit, not the log
            row["twin"] = {k: v for k, v in row["twin"].items() if k != "rehearsals"}
        rows.append(row)
        if progress:
            progress(f"{condition} seed {s}: {row['iterations']} real, "
                     f"{row.get('twin_executions', 0)} twin, accepted {row['success']}")
    env.close()
    return rows


def _job(args: tuple) -> list[dict[str, Any]]:
    return run_condition(*args)


def summarize_condition(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """First-real-execution acceptance (Wilson CI), real executions (median over all
    episodes, a failure counting its budget; bootstrap CI), twin executions, and the rest of
    the usual summary."""
    n = len(rows)
    first = sum(bool(r["first_execution_accepted"]) for r in rows)
    real = np.array([r["iterations"] for r in rows], float)
    twin = np.array([r.get("twin_executions", 0) for r in rows], float)
    ok = np.ones(n, bool)
    s = summarize(rows)
    return {
        "episodes": n,
        "first_accepted_rate": first / n if n else None,
        "first_accepted_ci": list(wilson_ci(first, n)) if n else None,
        "median_real_executions": float(np.median(real)) if n else None,
        "median_real_executions_ci": bootstrap_interval(real, ok, "median"),
        "mean_real_executions": float(real.mean()) if n else None,
        "mean_real_executions_ci": bootstrap_interval(real, ok, "mean"),
        "median_twin_executions": float(np.median(twin)) if n else None,
        "success_rate": s["success_rate"], "success_ci": s["ci"]["success_rate"],
        "mean_final_f1": s["mean_final_f1"], "mean_final_f1_ci": s["ci"]["mean_final_f1"],
        "twin_refused": sum(1 for r in rows if r.get("twin_refused")),
    }


def fit_summary(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    errs = [r["fit_errors"] for r in rows if r.get("fit_errors")]
    if not errs:
        return None
    w = np.array([e["width_mm"] for e in errs])
    o = np.array([e["end_offset_mm"] for e in errs])
    sec = np.array([e["seconds"] for e in errs if e.get("seconds") is not None])
    ok = np.ones(len(w), bool)
    return {"fits": len(errs),
            "median_width_error_mm": float(np.median(w)),
            "median_width_error_ci": bootstrap_interval(w, ok, "median"),
            "median_end_offset_error_mm": float(np.median(o)),
            "median_end_offset_error_ci": bootstrap_interval(o, ok, "median"),
            "worst_width_error_mm": float(w.max()), "worst_end_offset_error_mm": float(o.max()),
            "median_fit_seconds": float(np.median(sec)) if len(sec) else None,
            "worst_fit_seconds": float(sec.max()) if len(sec) else None,
            "within_targets": float(np.mean((w <= 0.15) & (o <= 0.3)))}


def twin_compare(env_id: str, policy: str, seeds: Sequence[int], precompensate: int = 5,
                 conditions: Sequence[str] = CONDITIONS, env_kwargs: dict[str, Any] | None = None,
                 workers: int = 1, progress: Callable[[str], None] | None = None
                 ) -> dict[str, Any]:
    """Every condition on the same seeds → the ``robodraw.twin_compare/1`` record."""
    from robodraw_core.records import provenance

    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        raise ValueError(f"conditions: expected some of {CONDITIONS}, got {bad}")
    kw = dict(env_kwargs or {})
    prov = provenance()  # the code as it was when the run started
    jobs = []
    chunks = max(1, workers)
    for c in conditions:
        for k in range(chunks):
            part = list(seeds)[k::chunks]
            if part:
                jobs.append((env_id, policy, c, part, precompensate, kw, None))
    t0 = time.perf_counter()
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            results = list(pool.map(_job, jobs))
    else:
        results = [run_condition(*j[:-1], progress) for j in jobs]
    by: dict[str, list[dict[str, Any]]] = {c: [] for c in conditions}
    for job, rows in zip(jobs, results):
        by[job[2]].extend(rows)
    for c in by:
        by[c].sort(key=lambda r: r["seed"])
    out: dict[str, Any] = {
        "schema": SCHEMA, "env_id": env_id, "env_kwargs": kw, "policy": policy,
        "precompensate": precompensate, "seeds": list(seeds),
        "n_of": "episodes (the same seeds, drawings, brushes and papers in every condition)",
        "conditions": {c: summarize_condition(by[c]) for c in conditions},
        "seconds": round(time.perf_counter() - t0, 1),
    }
    if "fitted" in by:
        out["fit"] = fit_summary(by["fitted"])
    if "none" in by:
        out["against_none"] = {
            c: {f: paired_difference(by[c], by["none"], f)
                for f in ("success_rate", "mean_iterations", "median_iterations_all")}
            for c in conditions if c != "none"}
    out["episodes"] = {c: [trim(r) for r in rows] for c, rows in by.items()}
    out["provenance"] = prov
    return out


#: what a record keeps of each episode (the fit's brush too: the twin it rehearsed on)
KEEP = ("seed", "condition", "iterations", "success", "reason", "final_reasons", "final_f1",
        "first_execution_accepted", "twin_executions", "twin_refused", "fit_errors", "z_mm",
        "seconds")


def trim(row: dict[str, Any]) -> dict[str, Any]:
    out = {k: row[k] for k in KEEP if k in row}
    fit = (row.get("twin") or {}).get("fit") if isinstance(row.get("twin"), dict) else None
    if fit:
        out["fit"] = {k: fit[k] for k in ("brush", "errors_mm", "evaluations", "seconds")
                      if k in fit}
    return out
