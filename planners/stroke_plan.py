"""Planned brush strokes as an executable ``DrawingPlan`` (per-point depth and rotation)."""

from __future__ import annotations

import numpy as np

from planners.stroke_result import StrokeResult
from planners.types import DrawingPlan, Junction, Stroke


def results_to_plan(results: list[StrokeResult], image_shape: tuple[int, int],
                    px_per_mm: float = 1.0 / 0.3, source: str = "") -> DrawingPlan:
    """A ``DrawingPlan`` of the generated strokes, in the given order, with per-point depth and
    brush rotation (the template's front follows the tangent); a free-end node at each end."""
    strokes: list[Stroke] = []
    nodes: list[Junction] = []
    for i, r in enumerate(results):
        a, b = 2 * i, 2 * i + 1
        strokes.append(Stroke(id=i, points=r.points, z_mm=r.z_mm, rotation_deg=r.angle_deg,
                              start_node=a, end_node=b, width_px=float(np.median(r.width_px))))
        nodes.append(Junction(a, r.points[0], float(r.width_px[0]) / 2, "free_end",
                              [(i, "start")]))
        nodes.append(Junction(b, r.points[-1], float(r.width_px[-1]) / 2, "free_end",
                              [(i, "end")]))
    meta = {"generator": "stroke_ga", "strokes": [r.summary() for r in results]}
    return DrawingPlan(image_shape=(int(image_shape[0]), int(image_shape[1])),
                       px_per_mm=px_per_mm, strokes=strokes, junctions=nodes, source=source,
                       meta=meta)
