"""What the drawing task asks of an execution: its assessment, quality, acceptance and reward.

Kept apart from the Gymnasium class (the panda-gym task/robot split) so the env only runs the
loop: execute, assess, observe. Everything here is a function of the plan, the assessment and
the configuration, never of the env's episode bookkeeping.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planners.types import DrawingPlan
from robodraw_env.env_config import EnvConfig
from robodraw_env.executor import Execution

#: node id → (ok, largest gap px): junction connected / free end covered
NodeStatus = dict[int, tuple[bool, float]]


def node_status(plan: DrawingPlan, a: Any) -> NodeStatus:
    """Node id → (ok, gap px): junction connected / free end covered, and the largest gap."""
    out: NodeStatus = {}
    for j in plan.junctions:
        gaps = [float(a.end_gap_px.get((sid, e), 0.0)) for sid, e in j.ends]
        gap = max(gaps) if gaps else 0.0
        if j.kind == "junction":
            ok = bool(a.junction_connected.get(j.id, True))
        else:
            ok = all(bool(a.end_covered.get((sid, e), True)) for sid, e in j.ends)
        out[j.id] = (ok, gap)
    return out


def width_ratio(a: Any) -> float:
    """Executed over target line width (0 for an empty target): how the depth answered."""
    return a.width_px / a.target_width_px if a.target_width_px > 0 else 0.0


class DrawingTask:
    """Acceptance, quality and reward of the iterative drawing task under one ``EnvConfig``."""

    def __init__(self, config: EnvConfig) -> None:
        from robodraw_env.vision.assess import AssessConfig

        self.config = config
        f = config.faithful
        self.assess_config = AssessConfig(
            thickness_threshold=config.thickness_threshold,
            thickness_upper=config.thickness_upper, min_iou=config.min_iou,
            require_ends_covered=config.require_ends_covered,
            acceptance=config.acceptance,
            measure_strokes=config.stroke_metrics or config.action == "strokes",
            stations=config.stations, tolerance_mm=f.tolerance_mm, end_short_mm=f.end_short_mm,
            end_over_mm=f.end_over_mm, width_tolerance=f.width_tolerance,
            width_tolerance_mm=f.width_tolerance_mm, centreline_mm=f.centreline_mm,
            centreline_width_frac=f.centreline_width_frac, min_coverage=f.min_coverage)

    def assess(self, target: np.ndarray, executed: np.ndarray, plan: DrawingPlan) -> Any:
        """The assessment of ``executed`` ink (rectified into the target's frame)."""
        from robodraw_env.vision.assess import assess

        return assess(target, executed, plan, self.assess_config)

    def quality(self, a: Any) -> float:
        """w_overlap · F1 (or IoU) + w_junctions · connected + w_ends · covered fraction."""
        r = self.config.reward
        overlap = a.f1 if r.metric == "f1" else a.iou
        conn = a.junction_connected
        cov = a.end_covered
        fc = float(np.mean(list(conn.values()))) if conn else 1.0
        fe = float(np.mean(list(cov.values()))) if cov else 1.0
        return r.w_overlap * overlap + r.w_junctions * fc + r.w_ends * fe

    @staticmethod
    def accepted(a: Any, execution: Execution) -> bool:
        """Terminated: accepted by the assessment, and the execution ran to its end (an
        aborted one keeps the previous assessment, which must not win again)."""
        return bool(a.accepted) and not execution.aborted

    def reward(self, quality: float, previous: float, terminated: bool) -> float:
        """Quality gain minus the cost of one execution, plus the bonus on acceptance."""
        r = self.config.reward
        return quality - previous - r.execution_cost + (r.accept_bonus if terminated else 0.0)

    def end(self, a: Any, execution: Execution, executions: int) -> tuple[bool, bool, str]:
        """How the episode stands after an execution — the one place that decides it, for
        the first execution (inside ``reset``) as for every later one: (terminated,
        truncated, reason), reason ``"accepted"``, the truncation's, or ``""`` while it goes on."""
        terminated = self.accepted(a, execution)
        why = self.truncation(execution, terminated, executions)
        return terminated, why is not None, "accepted" if terminated else (why or "")

    def truncation(self, execution: Execution, terminated: bool, executions: int) -> str | None:
        """Why the episode is truncated after this execution (``None``: it is not)."""
        if execution.aborted:
            return f"executor aborted: {execution.reason}"
        if not terminated and executions >= self.config.max_iterations:
            return "iteration budget"
        return None

    def metrics(self, plan: DrawingPlan, a: Any, target: np.ndarray, n_slots: int,
                executions: int) -> dict[str, Any]:
        """The assessment as ``info`` reports it."""
        n_nodes = len(plan.junctions)
        out = {
            "executions": executions,
            "z_mm": plan.z_offset_mm,
            "accepted": bool(a.accepted),
            "iou": float(a.iou),
            "f1": float(a.f1),
            "f1_tolerant": float(a.f1_tolerant),
            "faithful": bool(a.faithful) if a.strokes else None,
            "thickness_ratio": float(a.thickness_ratio),
            "junctions_connected": int(sum(a.junction_connected.values())),
            "junctions_total": len(a.junction_connected),
            "ends_covered": int(sum(a.end_covered.values())),
            "ends_total": len(a.end_covered),
            # executed ink outside the original, as a fraction of the original's ink: what
            # elongating too far (or pressing too deep) costs
            "ink_outside": float(a.O_r) / max(float(np.count_nonzero(target)), 1.0),
            "nodes": n_nodes,
            "nodes_merged": n_nodes - n_slots,
            "assessment": a.to_dict(),
        }
        if a.strokes:  # the per-stroke figures: ends, widths, centrelines (mm)
            out["faithful_reasons"] = list(a.faithful_reasons)
            f = self.config.faithful
            out.update(a.stroke_summary(plan.px_per_mm, f.end_short_mm, f.end_over_mm))
        return out

    def unfixable(self, plan: DrawingPlan, a: Any) -> list[dict[str, Any]]:
        """The open junctions elongation cannot close: no stroke ends there (a crossing), or
        every end there is already at the elongation limit."""
        limit = self.config.max_elongation_px
        out = []
        for j in plan.junctions:
            if j.kind != "junction" or a.junction_connected.get(j.id, True):
                continue
            if not j.ends:
                out.append({"node": j.id, "why": "open junction with no stroke end to elongate"})
            elif all(plan.elongation_px.get(e, 0.0) >= limit - 1e-6 for e in j.ends):
                out.append({"node": j.id, "why": "still open at the elongation limit "
                            f"({limit:g} px): elongating along "
                            "the end's tangent does not reach the other strokes"})
        return out
