"""A planned brush stroke, whichever planner made it, and the score they are compared by.

The GA (``planners.stroke_ga``) and the skeleton walk (``planners.stroke_skeleton``) both
return a :class:`StrokeResult`, so the stroke planner can pick the better one by :func:`iou`
and everything downstream (plans, previews, reports) reads one type.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planners.brush_templates import BrushLibrary


@dataclass
class StrokeResult:
    """A generated brush stroke: trajectory (px of the input image), pressure, depth, rendering."""

    points: np.ndarray  # (K, 2) trajectory, input-image px
    pressure: np.ndarray  # (K,) interpolated pressure level
    width_px: np.ndarray  # (K,) footprint width the pressure selects
    angle_deg: np.ndarray  # (K,) template orientation = tangent direction (brush z-rotation)
    z_mm: np.ndarray  # (K,) depth (≤ 0 presses)
    control_points: np.ndarray  # (m, 2) the chosen control points
    pressure_genes: np.ndarray  # (n,) pressure at the pressure points
    ink: np.ndarray  # (H, W) bool, the rendered stroke (template cores)
    image: np.ndarray  # (H, W) uint8 preview, ink black on white (spray rim grey)
    iou: float
    seconds: float
    history: np.ndarray  # best objective after each generation (index 0 = initial population)
    objective: float
    terms: dict[str, float]
    l_bit: int
    n_groups: int
    template: str
    refine_rounds: int = 0
    # objective (full-resolution px units) before and after each refinement round, measured at
    # the refinement's resolution: it continues ``history`` though not on exactly the same grid
    refine_history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    library: BrushLibrary | None = None  # the templates it was rendered with (input-image px)
    source: str = "ga"  # "ga", or "skeleton" where the skeleton walk painted the stroke better
    other_iou: float | None = None  # the IoU of the plan not chosen (plan_stroke)

    def summary(self) -> dict[str, Any]:
        """The scalar facts of the stroke, rounded for JSON reports."""
        return {"iou": round(self.iou, 4), "seconds": round(self.seconds, 3),
                "objective": round(self.objective, 2) if np.isfinite(self.objective) else None,
                "l_bit": self.l_bit,
                "n_groups": self.n_groups, "template": self.template,
                "refine_rounds": self.refine_rounds, "source": self.source,
                "other_iou": None if self.other_iou is None else round(self.other_iou, 4),
                "n_points": int(len(self.points)), "terms": self.terms}


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two masks (1 when both are empty)."""
    a, b = np.asarray(a, bool), np.asarray(b, bool)
    union = int((a | b).sum())
    return float((a & b).sum()) / union if union else 1.0
