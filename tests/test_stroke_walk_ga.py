"""The GA started from the skeleton walk (``planners.stroke_walk_ga``): its seed individual is
the walk, so what it returns is never below the walk; and it does improve a walk that leaves
room for it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planners.stroke_bench import synthetic_stroke
from planners.stroke_config import StrokeGAConfig
from planners.stroke_result import iou
from planners.stroke_skeleton import skeleton_plan
from planners.stroke_walk_ga import _decode, _prepare, _seed, _trajectory, refine_walk

FAST = StrokeGAConfig(walk_ga_n_ind=16, walk_ga_n_gen=12)


def test_the_seed_individual_is_the_walk() -> None:
    mask, _ = synthetic_stroke(np.random.default_rng(7), 160)
    walk = skeleton_plan(mask, FAST)
    w, (x0, y0) = _prepare(mask, walk)
    seed = _seed(2 * FAST.walk_ga_knots + 2)
    lat, dp, ends = (v[0] for v in _decode(seed[None], FAST.walk_ga_knots))
    assert not lat.any() and not dp.any() and not ends.any()
    pts, ang, pres = _trajectory(w, lat, dp, ends, FAST, 1)
    assert np.allclose(pts + [x0, y0], walk.points) and np.allclose(pres, walk.pressure)


@pytest.mark.parametrize("seed", [31, 32, 33, 34])
def test_the_refined_stroke_is_never_below_its_seed(seed: int) -> None:
    # tapered strokes from seeds used for no setting; the start point estimated
    mask, _ = synthetic_stroke(np.random.default_rng(seed), 160)
    walk = skeleton_plan(mask, FAST)
    r = refine_walk(mask, FAST, np.random.default_rng(0), walk=walk)
    assert r.iou >= walk.iou and r.other_iou == pytest.approx(walk.iou)
    assert iou(r.ink, mask) == pytest.approx(r.iou)
    assert r.source in ("walk_ga", "skeleton") and (r.source == "walk_ga") == (r.iou > walk.iou)
    h = np.asarray(r.history)
    assert len(h) == FAST.walk_ga_n_gen + 1 and (np.diff(h) <= 1e-12).all()  # elitist


def test_it_repairs_a_walk_that_leaves_room_and_is_deterministic() -> None:
    # a walk pressing too lightly along its whole length: the pressure genes must find it
    mask, _ = synthetic_stroke(np.random.default_rng(35), 160)
    walk = skeleton_plan(mask, FAST)
    thin = dataclasses.replace(walk, pressure=np.maximum(walk.pressure - 3.0, 1.0))
    assert walk.library is not None
    from planners.brush_templates import fill_stamps

    ink = fill_stamps(np.zeros(mask.shape, np.uint8), walk.library.polygons(
        thin.points, np.deg2rad(thin.angle_deg), thin.pressure)).astype(bool)
    thin = dataclasses.replace(thin, ink=ink, iou=iou(ink, mask))
    a = refine_walk(mask, FAST, np.random.default_rng(1), walk=thin)
    b = refine_walk(mask, FAST, np.random.default_rng(1), walk=thin)
    assert a.source == "walk_ga" and a.iou > thin.iou + 0.02
    assert np.array_equal(a.points, b.points) and a.iou == b.iou


def test_no_generations_returns_the_walk() -> None:
    mask, _ = synthetic_stroke(np.random.default_rng(36), 120)
    walk = skeleton_plan(mask, FAST)
    r = refine_walk(mask, dataclasses.replace(FAST, walk_ga_n_gen=0), walk=walk)
    assert r.source == "skeleton" and r.iou == walk.iou
