"""The stroke planner (``plan_stroke``): the skeleton walk refined by the GA started from it
(and, with ``scratch_ga``, the GA from scratch beside it, whichever paints the stroke better),
on strokes the GA was not tuned on, with the start point estimated."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planners.brush_templates import BrushLibrary, fill_stamps
from planners.stroke_bench import disc_baseline, synthetic_stroke
from planners.stroke_config import StrokeGAConfig
from planners.stroke_ga import generate_stroke, plan_stroke
from planners.stroke_result import iou
from planners.stroke_skeleton import skeleton_plan, skeleton_walk
from planners.stroke_walk_ga import refine_walk

FAST = StrokeGAConfig(n_ind=30, n_gen=25, refine_rounds=8, ga_max_side_px=96,
                      refine_max_side_px=200)


def _drop_stroke() -> np.ndarray:
    """A stroke painted with water-drop templates along a curve: not a union of discs."""
    lib = BrushLibrary("water_drop", max_size_px=60.0)
    t = np.linspace(0, 1, 200)[:, None]
    pts = (1 - t) ** 2 * np.array([30.0, 30.0]) + 2 * t * (1 - t) * np.array([90.0, 20.0]) \
        + t**2 * np.array([160.0, 100.0])
    d = np.gradient(pts, axis=0)
    pres = 35.0 - 25.0 * t[:, 0]
    return fill_stamps(np.zeros((140, 200), np.uint8),
                       lib.polygons(pts, np.arctan2(d[:, 1], d[:, 0]), pres)).astype(bool)


@pytest.mark.parametrize("seed", [4242, 5151])
def test_the_planner_beats_the_disc_baseline_on_an_untuned_stroke(seed: int) -> None:
    # tapered strokes from seeds never used to choose a setting; no start point given
    mask, _true_start = synthetic_stroke(np.random.default_rng(seed), 200)
    r = plan_stroke(mask, FAST, np.random.default_rng(0))
    seed_walk = skeleton_plan(mask, FAST)
    walk = refine_walk(mask, FAST, np.random.default_rng(0), walk=seed_walk)
    disc = iou(disc_baseline(mask), mask)
    # by default: the walk refined by its GA, never below the walk; no GA from scratch
    assert r.iou == pytest.approx(walk.iou) and r.source == walk.source
    assert r.source in ("walk_ga", "skeleton") and r.iou >= seed_walk.iou
    assert r.other_iou == pytest.approx(seed_walk.iou)
    assert r.iou >= disc + 0.002
    assert iou(r.ink, mask) == pytest.approx(r.iou)


def test_with_the_scratch_ga_the_planner_keeps_the_better_and_says_which() -> None:
    mask, _true_start = synthetic_stroke(np.random.default_rng(4242), 200)
    cfg = dataclasses.replace(FAST, scratch_ga=True)
    r = plan_stroke(mask, cfg, np.random.default_rng(0))
    rng = np.random.default_rng(0)  # the planner's stream: the GA, then the walk's GA
    ga = generate_stroke(mask, cfg, rng)
    walk = refine_walk(mask, cfg, rng, walk=skeleton_plan(mask, cfg))
    assert r.iou == pytest.approx(max(ga.iou, walk.iou))
    assert r.source == ("ga" if ga.iou >= walk.iou else walk.source)
    assert r.other_iou == pytest.approx(min(ga.iou, walk.iou))


def test_a_ga_wins_where_the_brush_is_not_a_disc() -> None:
    # with water-drop templates a walk stamping drops as wide as the ink overpaints; the GA
    # started from the walk chooses trajectory and pressure for the drop
    mask = _drop_stroke()
    cfg = dataclasses.replace(FAST, template="water_drop")
    r = plan_stroke(mask, cfg, np.random.default_rng(0))
    walk = skeleton_plan(mask, cfg)
    assert r.source == "walk_ga" and r.other_iou == pytest.approx(walk.iou)
    assert r.iou > walk.iou + 0.005


def test_without_fallback_the_plan_is_the_ga_alone() -> None:
    mask, _ = synthetic_stroke(np.random.default_rng(4242), 200)
    r = plan_stroke(mask, dataclasses.replace(FAST, fallback=False), np.random.default_rng(0))
    assert r.source == "ga" and r.other_iou is None


def test_the_skeleton_walk_is_one_path_over_every_skeleton_pixel() -> None:
    # a stroke with a side branch: the walk goes out along it and back
    from planners.ground_truth import render

    gray = render([np.array([[20.0, 60.0], [180.0, 60.0]]),
                   np.array([[100.0, 60.0], [100.0, 20.0]])], (100, 200), 9.0)
    mask = gray < 128
    pts, hw = skeleton_walk(mask)
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert step.max() < 1.5  # 8-connected: never jumps
    assert pts[0][0] < 40 and pts[-1][0] > 160  # left to right (estimated start), branch inside
    assert pts[:, 1].min() < 30  # went up the side branch
    r = skeleton_plan(mask)
    assert r.source == "skeleton" and r.iou > 0.9 and (r.z_mm <= 0).all()
    assert len(r.points) == len(r.z_mm) == len(r.angle_deg)
