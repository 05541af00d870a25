"""One episode of a policy in an env, as a JSON-ready record.

A record says how many (real) executions it took — rehearsals on the brush twin are
counted apart, in ``twin_executions`` — whether it was accepted (and the env's
``reason``), its final F1 / IoU, the fraction of junctions connected and ends covered, the
ink drawn outside the target (overshoot), and the same figures after every execution
(``per_iteration``). :mod:`agents.evaluation.stats` reduces records to summaries.
"""

from __future__ import annotations

from collections.abc import Callable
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
    # the first execution can end the episode already (accepted, or the executor aborted)
    terminated, truncated = bool(info.get("terminated")), bool(info.get("truncated"))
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
        # why the last execution was not accepted (empty when it was)
        "final_reasons": list(info.get("assessment", {}).get("reasons", [])),
        **_stroke_figures(info),
        "return": total,
        "per_iteration": per_iter,
    }
    if "unfixable" in info:
        row["unfixable"] = jsonable(info["unfixable"])
    row["first_execution_accepted"] = bool(per_iter[0]["accepted"])
    if "twin_executions" in info:  # pre-compensated: rehearsals on the brush twin, apart
        row["twin_executions"] = int(info["twin_executions"])
        if "twin" in info:
            row["twin"] = jsonable(info["twin"])
        if "twin_refused" in info:
            row["twin_refused"] = str(info["twin_refused"])
    return row


#: the per-stroke figures of an execution's ``info`` (envs that measure strokes)
STROKE_FIGURES = ("faithful", "width_error", "centreline_p95_mm", "centreline_mean_mm",
                  "end_short_mm", "end_over_mm")


def _stroke_figures(info: dict[str, Any]) -> dict[str, Any]:
    """The final execution's tolerant F1 and per-stroke figures (None where not measured):
    ends reached, overshoot, width error, centreline deviation."""
    out: dict[str, Any] = {"final_f1_tolerant": _float_or_none(info.get("f1_tolerant"))}
    for k in STROKE_FIGURES:
        v = info.get(k)
        out[k] = None if v is None else (bool(v) if k == "faithful" else float(v))
    if "ends_free" in info:
        out["ends_reached"] = int(info["ends_reached"])
        out["ends_free"] = int(info["ends_free"])
        out["end_reached_fraction"] = _fraction(info["ends_reached"], info["ends_free"])
    return out


def _fraction(k: int, n: int) -> float:
    """k of n; a drawing without such nodes has them all (as the env's quality counts it)."""
    return float(k) / n if n else 1.0


def _float_or_none(x: Any) -> float | None:
    return None if x is None else float(x)


def _figures(info: dict[str, Any], reward: float) -> dict[str, Any]:
    out = {k: info[k] for k in ("executions", "z_mm", "iou", "f1", "thickness_ratio",
                                "junctions_connected", "junctions_total", "ends_covered",
                                "ends_total", "accepted")}
    for k in ("f1_tolerant", "width_error", "centreline_p95_mm"):
        if info.get(k) is not None:
            out[k] = float(info[k])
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
