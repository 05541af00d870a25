"""One input file → a drawing plan: the reusable core of ``robodraw plan`` and ``robodraw demo``."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planners.order import order_strokes
from planners.settings import PlannerConfig
from planners.types import Drawing, DrawingPlan
from robodraw_core.errors import InputError

TABLET_SUFFIXES = (".inkml", ".csv")


@dataclass
class PlanResult:
    path: str
    plan: DrawingPlan
    drawing: Drawing | None
    seconds: float
    notes: list[str] = field(default_factory=list)


def plan_from_tablet(path: str | Path) -> DrawingPlan:
    """InkML / CSV pen recordings, via ``planners.inkml`` (built on its own branch)."""
    try:
        from planners.inkml import plan_from_file
    except ModuleNotFoundError as exc:
        if exc.name == "planners.inkml":
            raise InputError(f"{path}: InkML/CSV input is not available in this build "
                             "(planners.inkml is missing)") from None
        raise
    return plan_from_file(path)


def plan_file(path: str | Path, config: PlannerConfig | None = None, order: str | None = "best",
              allow_reverse: bool | None = True,
              rng: np.random.Generator | None = None) -> PlanResult:
    """Load, extract and order one image (or tablet recording); time it; collect notes.

    ``order=None`` / ``allow_reverse=None`` pick the default for the input: an image is
    ordered by the ``best`` solver with reversal allowed; a tablet recording keeps the
    writer's stroke order and directions (they carry meaning in calligraphy).
    """
    from planners.drawing_io import PolarityWarning, load_drawing
    from planners.extract import extract_plan

    cfg = config or PlannerConfig()
    p = Path(path)
    notes: list[str] = []
    t0 = time.perf_counter()
    drawing: Drawing | None = None
    tablet = p.suffix.lower() in TABLET_SUFFIXES
    if order is None:
        order = None if tablet else "best"
    if allow_reverse is None:
        allow_reverse = not tablet
    if tablet:
        plan = plan_from_tablet(p)
    else:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PolarityWarning)
            drawing = load_drawing(p, cfg.image.px_per_mm, threshold=cfg.image.threshold,
                                   polarity=cfg.image.polarity)
        notes += [str(w.message) for w in caught if issubclass(w.category, PolarityWarning)]
        plan = extract_plan(drawing, cfg.extract)
    if order is not None:
        plan = order_strokes(plan, method=order, allow_reverse=allow_reverse, rng=rng,
                             config=cfg.order)
    return PlanResult(str(path), plan, drawing, time.perf_counter() - t0, notes)


def plan_summary(result: PlanResult) -> dict:
    """The ``robodraw plan --json`` record of one input."""
    plan = result.plan
    return {
        "image": result.path,
        "strokes": [{"points": np.round(s.points, 2).tolist()} for s in plan.strokes],
        "junctions": [{"xy": np.round(j.xy, 2).tolist(), "radius": round(j.radius, 3)}
                      for j in plan.junctions if j.kind == "junction"],
        "pen_up_px": round(plan.pen_up_px(), 3),
        "seconds": round(result.seconds, 4),
    }
