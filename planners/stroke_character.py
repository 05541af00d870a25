"""A character is several strokes: separate, generate each with the GA, recombine (Fig 6.27).

The strokes are found by the line-drawing extraction (``planners.extract``: skeleton graph,
junctions, Eqn 3.5 reconnection, so a stroke crossing another stays whole), each centreline is
oriented the calligraphic way (top to bottom, left to right for a horizontal stroke), the
order comes from the stroke-order solver (``planners.order``, no reversal), and every ink pixel
goes to the stroke whose centreline is nearest — or to several where their bodies overlap (a
pixel within 0.55 × its width of a centreline belongs to that stroke too), so a crossing is
painted by both strokes as a calligrapher would.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from planners.stroke_config import StrokeGAConfig
from planners.stroke_ga import plan_stroke
from planners.stroke_plan import results_to_plan
from planners.stroke_result import StrokeResult, iou
from planners.types import Drawing, DrawingPlan, Stroke
from robodraw_core.errors import InputError


@dataclass
class CharacterResult:
    """The generated strokes in execution order, their union and the executable plan."""

    strokes: list[StrokeResult]
    masks: list[np.ndarray]
    ink: np.ndarray
    image: np.ndarray
    iou: float
    seconds: float
    plan: DrawingPlan


def _calligraphic(s: Stroke) -> Stroke:
    d = s.end - s.start
    flip = (d[0] < 0) if abs(d[1]) < 0.5 * abs(d[0]) else (d[1] < 0)
    return s.reversed() if flip else s


def split_strokes(mask: np.ndarray, px_per_mm: float = 1.0 / 0.3,
                  min_area_px: int = 12) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Stroke masks and their start points (px), in the stroke-order solver's order."""
    from planners.extract import extract_plan
    from planners.order import order_strokes

    ink = np.asarray(mask).astype(bool)
    if not ink.any():
        raise InputError("character image: no ink")
    plan = extract_plan(Drawing(ink=ink, px_per_mm=px_per_mm))
    if not plan.strokes:
        raise InputError("character image: no strokes found")
    plan.strokes = [_calligraphic(s) for s in plan.strokes]
    plan = order_strokes(plan, method="best", allow_reverse=False)
    dists = []
    widths = []
    dt_ink = cv2.distanceTransform(np.pad(ink, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
    for s in plan.strokes:
        canvas = np.full(ink.shape, 255, np.uint8)
        pts = np.round(s.points).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(canvas, [pts], False, 0, 1)
        if len(s.points) == 1:
            canvas[int(pts[0, 0, 1]), int(pts[0, 0, 0])] = 0
        dists.append(cv2.distanceTransform(canvas, cv2.DIST_L2, 5))
        xi = np.clip(pts[:, 0, 0], 0, ink.shape[1] - 1)
        yi = np.clip(pts[:, 0, 1], 0, ink.shape[0] - 1)
        widths.append(2.0 * float(np.median(dt_ink[yi, xi])))
    d = np.stack(dists)
    dmin = d.min(axis=0)
    masks, starts = [], []
    for k, s in enumerate(plan.strokes):
        own = ink & ((d[k] <= dmin + 1.0) | (d[k] <= 0.55 * widths[k]))
        if own.sum() >= min_area_px:
            masks.append(own)
            starts.append(s.start.copy())
    return masks, starts


def generate_character(mask: np.ndarray, config: StrokeGAConfig | None = None,
                       rng: np.random.Generator | None = None) -> CharacterResult:
    """A brush plan for every stroke of a character image (``plan_stroke``: the skeleton walk
    refined by the GA started from it), recombined into one plan."""
    cfg = config or StrokeGAConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    ink = np.asarray(mask).astype(bool)
    masks, starts = split_strokes(ink, cfg.px_per_mm)
    results = [plan_stroke(m, cfg, rng, start_hint=s) for m, s in zip(masks, starts)]
    union = np.zeros(ink.shape, bool)
    image = np.full(ink.shape, 255, np.uint8)
    for r in results:
        union |= r.ink
        image = np.minimum(image, r.image)
    plan = results_to_plan(results, ink.shape, cfg.px_per_mm)
    return CharacterResult(results, masks, union, image, iou(union, ink),
                           time.perf_counter() - t0, plan)
