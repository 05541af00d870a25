"""Raster/ink → vector drawing plans: stroke extraction, junctions, stroke order, exports.

Knows nothing of the env, torch or Stable-Baselines3; its errors and config loading are the
foundation's (:mod:`robodraw_core`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planners.types import Drawing, DrawingPlan, Junction, Stroke, TrajectoryStroke

if TYPE_CHECKING:
    import numpy as np

    from planners.extract import ExtractConfig
    from planners.order import OrderConfig


def plan_drawing(drawing: Drawing, extract_config: ExtractConfig | None = None,
                 order: str = "best", allow_reverse: bool = True,
                 rng: np.random.Generator | None = None,
                 order_config: OrderConfig | None = None) -> DrawingPlan:
    """Extract the strokes of ``drawing`` (thesis §3.1–3.5) and put them in execution order."""
    from planners.extract import extract_plan
    from planners.order import order_strokes

    plan = extract_plan(drawing, extract_config)
    return order_strokes(plan, method=order, allow_reverse=allow_reverse, rng=rng,
                         config=order_config)


__all__ = [
    "Drawing",
    "DrawingPlan",
    "Junction",
    "Stroke",
    "TrajectoryStroke",
    "plan_drawing",
]
