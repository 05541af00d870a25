"""The pymunk tuft: the sim fails the way the thesis's robot failed (offset effect, lag,
corner cutting, end gaps that depend on approach direction and speed)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners.types import DrawingPlan, Junction, Stroke
from robodraw_env.corners import split_hairpins
from robodraw_env.sim import library
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig, PaperConfig, RandomizeConfig, SimConfig
from robodraw_env.sim.sim_executor import SimExecutor
from robodraw_env.sim.surrogate import compare
from robodraw_env.sim.tuft import contact_points, simulate_tuft
from robodraw_env.vision.assess import assess
from tests.sim_helpers import STRONG_OFFSET

FLAT = SimConfig(paper=PaperConfig(height_std_mm=0.0, sheet_std_mm=0.0, tilt_mm_per_100mm=0.0),
                 randomize=RandomizeConfig(enabled=False), render_camera=False)
PPM = 4.0


def _front_gap(depth: float, brush: BrushConfig | None = None) -> tuple[float, float]:
    """(how far the ink stops short of a straight stroke's end, tip lag mid-stroke), mm."""
    p = BrushParams.from_config(brush or BrushConfig())
    hold = np.stack([np.arange(0, 30, 0.3), np.zeros(100)], axis=1)
    r = simulate_tuft([hold], [np.full(len(hold), depth)], p, 0.015, 5)
    xy, rad = contact_points(p, r.nodes[0], np.full(len(r.nodes[0]), depth), 12)
    front = float(np.max(xy[-1, :, 0] + rad[-1]))
    return hold[-1, 0] - front, float(hold[50, 0] - r.nodes[0][50, -1, 0])


def test_offset_effect_emerges_and_grows_with_depth() -> None:
    gaps, lags = zip(*(_front_gap(d) for d in (0.35, 0.95, 1.85)))
    # ink stops short of the end, more so the harder the brush is pressed (the fitted brush:
    # ≈0.4 mm at a light touch to ≈1 mm at −1.8 mm, docs/fits/tuft_thesis_cases.json)
    assert 0.2 < gaps[0] < gaps[1] < gaps[2] < 6.0 and gaps[2] > 2 * gaps[0]
    assert lags[0] < lags[1] < lags[2]


def test_a_stiffer_brush_falls_short_less() -> None:
    soft, _ = _front_gap(0.95, replace(BrushConfig(), stiffness_N_m=14.0))
    stiff, _ = _front_gap(0.95, replace(BrushConfig(), stiffness_N_m=30.0))
    assert stiff < soft - 0.3


def test_footprint_lengthens_along_the_drag_as_the_belly_lays_down() -> None:
    p = BrushParams.from_config(BrushConfig())
    hold = np.stack([np.arange(0, 30, 0.3), np.zeros(100)], axis=1)
    lengths = []
    for d in (0.2, 1.5):
        r = simulate_tuft([hold], [np.full(100, d)], p, 0.015, 2)
        xy, rad = contact_points(p, r.nodes[0], np.full(len(r.nodes[0]), d), 12)
        touching = xy[60][rad[60] > 0]
        lengths.append(float(np.ptp(touching[:, 0])))
    assert lengths[1] > 2.0 * lengths[0]


def test_the_tuft_cuts_a_corner() -> None:
    p = BrushParams.from_config(BrushConfig())
    a = np.stack([np.arange(0, 20, 0.3), np.zeros(67)], axis=1)
    b = np.stack([np.full(50, a[-1, 0]), np.arange(1, 51) * 0.3], axis=1)
    r = simulate_tuft([np.vstack([a, b])], [np.full(117, 1.0)], p, 0.015, 5)
    assert np.min(np.linalg.norm(r.nodes[0][:, -1] - a[-1], axis=1)) > 0.5


def _t_plan(z: float, stem_elongation: float = 0.0) -> DrawingPlan:
    bar = Stroke(0, np.stack([np.linspace(20, 180, 81), np.full(81, 100.0)], 1), z_mm=z)
    stem = Stroke(1, np.stack([np.full(41, 100.0), np.linspace(180, 100, 41)], 1), z_mm=z,
                  end_node=0)
    plan = DrawingPlan((220, 200), PPM, [bar, stem],
                       junctions=[Junction(0, (100.0, 100.0), 6.0, "junction", [(1, "end")])])
    if stem_elongation:
        plan.elongate(1, "end", stem_elongation)
    return plan


def _target() -> np.ndarray:
    import cv2

    t = np.zeros((220, 200), np.uint8)
    cv2.line(t, (20, 100), (180, 100), 1, 7)
    cv2.line(t, (100, 180), (100, 100), 1, 7)
    return t.astype(bool)


def test_a_t_junction_stays_open_until_the_stem_is_elongated() -> None:
    ex = SimExecutor(replace(FLAT, brush=STRONG_OFFSET))
    ex.reset(np.random.default_rng(0))
    target = _target()
    open_ = assess(target, ex.execute(_t_plan(-0.9), np.random.default_rng(1)).ink > 0.5,
                   _t_plan(-0.9))
    assert not open_.junction_connected[0]
    assert open_.end_gap_px[(1, "end")] > 2.0  # the gap is measured, not just flagged
    closed = assess(target, ex.execute(_t_plan(-0.9, 16.0), np.random.default_rng(1)).ink > 0.5,
                    _t_plan(-0.9, 16.0))
    assert closed.junction_connected[0]


def test_surrogate_matches_the_tuft_at_varying_depth() -> None:
    # the comparison sheet holds constant depths from -0.3 to -1.8 mm and two depth ramps
    fit = compare(BrushConfig())
    assert fit.end_gap_err_mm <= 0.5  # within 2 px of the sheet (0.25 mm/px)
    assert fit.lag_err_mm <= 0.4
    assert fit.ink_iou >= 0.95


def test_library_splits_are_disjoint_and_sampled_from_their_split() -> None:
    for kind in ("brush", "paper"):
        names = {s: {e.name for e in library.entries(kind, s)} for s in library.SPLITS}
        assert all(names.values())
        assert not (names["train"] & names["test"]) and not (names["val"] & names["test"])
    rng = np.random.default_rng(0)
    for _ in range(20):
        b, p = library.sample(rng, "test")
        assert b is not None and b.split == "test" and p is not None and p.split == "test"
    with pytest.raises(ValueError):
        library.entries("brush", "holdout")


def test_brushes_need_different_depths() -> None:
    widths = {}
    for name in ("small-weasel", "large-goat"):
        cfg = library.by_name("brush", name).apply(BrushConfig())  # type: ignore[union-attr]
        widths[name] = float(BrushParams.from_config(cfg).width_mm(np.array([1.0]))[0])
    assert widths["large-goat"] > 1.4 * widths["small-weasel"]


def test_episode_draws_brush_and_paper_from_the_configured_split() -> None:
    cfg = replace(SimConfig(render_camera=False), randomize=replace(RandomizeConfig(), library="val"))
    ex = SimExecutor(cfg)
    seen = set()
    for seed in range(6):
        ex.reset(np.random.default_rng(seed))
        seen.add(ex.episode.brush_name)
    assert seen <= {e.name for e in library.entries("brush", "val")} and len(seen) >= 1


def test_a_light_stroke_starts_late_on_its_pen_down_ramp() -> None:
    ex = SimExecutor(FLAT)
    ex.reset(np.random.default_rng(0))
    starts = []
    for z in (-0.3, -1.5):
        s = Stroke(0, np.stack([np.linspace(40, 160, 61), np.full(61, 50.0)], 1), z_mm=z)
        ink = ex.execute(DrawingPlan((100, 200), PPM, [s]), np.random.default_rng(1)).ink > 0.5
        cols = np.flatnonzero(ink.any(axis=0))
        starts.append(cols.min() - 40)
    assert starts[0] > starts[1] + 2  # px: the shallow stroke's ink begins further in


def test_hairpin_is_split_into_two_strokes_with_a_corner_node() -> None:
    down = np.stack([np.full(30, 50.0), np.linspace(10, 80, 30)], 1)
    up = np.stack([np.linspace(50, 70, 30), np.linspace(80, 10, 30)], 1)
    s = Stroke(0, np.vstack([down, up[1:]]), z_mm=0.0, start_node=5, end_node=6)
    plan = DrawingPlan((100, 100), 3.0, [s], junctions=[
        Junction(5, down[0], 2.0, "free_end", [(0, "start")]),
        Junction(6, up[-1], 2.0, "free_end", [(0, "end")])])
    out = split_hairpins(plan)
    assert len(out.strokes) == 2 and out.meta["hairpins_split"] == 1
    corner = [j for j in out.junctions if j.id not in (5, 6)][0]
    assert sorted(corner.ends) == sorted([(0, "end"), (1, "start")])
    assert np.linalg.norm(corner.xy - down[-1]) < 3.0
    assert out.junction_by_id(6).ends == [(1, "end")]
    assert len(plan.strokes) == 1  # the input plan is left alone


def test_end_gap_depends_on_the_approach_direction_and_speed() -> None:
    """The pressed hairs splay along the brush's lean: a stroke ending along the lean falls
    short less than one ending against it; a faster approach (more drag) trails more."""
    p = BrushParams.from_config(BrushConfig(lean_mm_per_mm=0.5))
    depth = 1.2
    gaps = []
    for sign in (1.0, -1.0):
        hold = np.stack([sign * np.arange(0, 30, 0.3), np.zeros(100)], axis=1)
        lean = [np.tile([0.5 * depth, 0.0], (100, 1))]  # leaning towards +x
        r = simulate_tuft([hold], [np.full(100, depth)], p, 0.015, 3, lean)
        xy, rad = contact_points(p, r.nodes[0], np.full(len(r.nodes[0]), depth), 12)
        reach = np.max(sign * xy[-1, :, 0] + rad[-1])
        gaps.append(30 * 0.997 - reach)
    assert gaps[1] > gaps[0] + 0.5
    lags = []
    for feed in (10.0, 40.0):
        q = BrushParams.from_config(BrushConfig(feed_mm_s=feed))
        dt = 0.3 / feed
        hold = np.stack([np.arange(0, 30, 0.3), np.zeros(100)], axis=1)
        r = simulate_tuft([hold], [np.full(100, depth)], q, dt, 1)
        lags.append(hold[60, 0] - r.nodes[0][60, -1, 0])
    assert lags[1] > lags[0] + 0.1
