"""Extraction cases a new user's drawings bring, each with a known answer: hooks (a corner
inside one stroke), overshoot ticks at T and L joints, junctions closer than a line width, and
crossings of unequal widths."""

from __future__ import annotations

import numpy as np
import pytest

from planners.extract import ExtractConfig, extract_plan
from planners.ground_truth import densify, render, strokes_recovered
from planners.types import Drawing, DrawingPlan


def _junctions(plan: DrawingPlan) -> np.ndarray:
    return np.array([j.xy for j in plan.junctions if j.kind == "junction"]).reshape(-1, 2)


def _plan(strokes: list[np.ndarray], width: float, size: int = 240,
          config: ExtractConfig | None = None) -> DrawingPlan:
    return extract_plan(Drawing(ink=render(strokes, (size, size), width) < 128), config)


def _hook(deflection_deg: float) -> np.ndarray:
    """Down 120 px, then on for 50 px after turning by ``deflection_deg`` (180 = straight back)."""
    th = np.radians(deflection_deg)
    p0, p1 = np.array([120.0, 40.0]), np.array([120.0, 160.0])
    p2 = p1 + np.array([-np.sin(th), np.cos(th)]) * 50
    return np.array([p0, p1, p2])


@pytest.mark.parametrize("deflection", [120.0, 145.0, 160.0])
@pytest.mark.parametrize("width", [4.0, 8.0])
def test_a_hook_is_one_stroke_with_no_junction(deflection: float, width: float) -> None:
    # a corner inside one stroke, turning far more than θ_thre (45°). (A 90° turn to the left
    # at the bottom of a vertical is what two strokes ending at a box's corner look like:
    # test_extract_corners.)
    hook = _hook(deflection)
    plan = _plan([hook], width)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    assert strokes_recovered([densify(hook)], [plan.strokes[0].points], width).all()


def test_without_the_hook_rule_a_sharp_hook_breaks_in_two() -> None:
    # the rule is what makes the case above pass: the thick wedge at the tip of a hook leaves
    # a branch point with a stub to the tip
    hook = _hook(160.0)
    off = ExtractConfig(hook_stub_factor=0.0, corner_stub_factor=0.0)
    assert len(_junctions(_plan([hook], 8.0, config=off))) == 1
    assert len(_junctions(_plan([hook], 8.0))) == 0


@pytest.mark.parametrize("overshoot_w", [0.3, 0.6, 1.0])
@pytest.mark.parametrize("width", [4.0, 9.0])
def test_an_overshoot_tick_at_a_tee_is_no_extra_stroke(overshoot_w: float, width: float) -> None:
    # the stem of a T runs past the bar by a fraction of a line width
    bar = np.array([[40.0, 100.0], [200.0, 100.0]])
    stem = np.array([[120.0, 200.0], [120.0, 100.0 - overshoot_w * width]])
    plan = _plan([bar, stem], width)
    assert len(plan.strokes) == 2
    j = _junctions(plan)
    assert len(j) == 1 and np.linalg.norm(j[0] - (120, 100)) < 1.5 * width
    assert strokes_recovered([densify(bar), densify(stem)], [s.points for s in plan.strokes],
                             width).all()


@pytest.mark.parametrize("corner", ["bottom_right", "bottom_left"])
@pytest.mark.parametrize("overshoot_w", [0.2, 0.35])
@pytest.mark.parametrize("width", [4.0, 9.0])
def test_overshoot_ticks_at_an_l_corner_make_no_false_junction(corner: str, overshoot_w: float,
                                                                width: float) -> None:
    # two strokes meeting at their ends, each running a little past the other: less than
    # half a line width is a tick (a line width is an overhang, a junction: test_extract_corners)
    t = overshoot_w * width
    if corner == "bottom_right":  # both end at the corner: no pen path turns it, two strokes
        a = np.array([[200.0, 40.0], [200.0, 180.0 + t]])
        b = np.array([[60.0, 180.0], [200.0 + t, 180.0]])
    else:  # down, then right, both arms free: a 竖折 as much as two strokes
        a = np.array([[60.0, 40.0], [60.0, 180.0 + t]])
        b = np.array([[60.0 - t, 180.0], [200.0, 180.0]])
    plan = _plan([a, b], width)
    assert len(_junctions(plan)) == 0
    found = [s.points for s in plan.strokes]
    truth = [densify(a), densify(b)]
    if corner == "bottom_right":
        assert strokes_recovered(truth, found, width).all()
    else:  # one stroke or two, the ink is traced and nothing is left over
        assert strokes_recovered(truth, found, width, alone=False).all() and len(found) <= 2


@pytest.mark.parametrize("offset_w", [0.0, 0.4, 0.8])
def test_two_tees_closer_than_a_line_width_are_one_junction(offset_w: float) -> None:
    # bars join a post from the left and the right, offset by less than a line width
    w = 8.0
    post = np.array([[120.0, 30.0], [120.0, 210.0]])
    left = np.array([[30.0, 110.0], [120.0, 110.0]])
    right = np.array([[120.0, 110.0 + offset_w * w], [210.0, 110.0 + offset_w * w]])
    plan = _plan([post, left, right], w)
    j = _junctions(plan)
    assert len(j) == 1
    assert np.linalg.norm(j[0] - (120, 110 + offset_w * w / 2)) < w
    truth = [densify(s) for s in (post, left, right)]
    # the bars are drawn as one: the lenient count, one extracted stroke may cover both
    assert strokes_recovered(truth, [s.points for s in plan.strokes], w, alone=False).all()
    # the post passes straight through; the two bars continue each other
    assert len(plan.strokes) == 2


@pytest.mark.parametrize("thin, thick", [(3.0, 12.0), (4.0, 10.0)])
def test_a_crossing_of_unequal_widths_keeps_both_strokes_whole(thin: float, thick: float) -> None:
    h = np.array([[30.0, 120.0], [210.0, 120.0]])
    v = np.array([[110.0, 30.0], [130.0, 210.0]])
    gray = np.minimum(render([h], (240, 240), thick), render([v], (240, 240), thin))
    plan = extract_plan(Drawing(ink=gray < 128))
    assert len(plan.strokes) == 2
    j = _junctions(plan)
    assert len(j) == 1 and np.linalg.norm(j[0] - (120, 120)) < thick
    assert strokes_recovered([densify(h)], [plan.strokes[0].points, plan.strokes[1].points], thick).all()
    assert strokes_recovered([densify(v)], [plan.strokes[0].points, plan.strokes[1].points], thin).all()


@pytest.mark.parametrize("width", [4.0, 11.0])
@pytest.mark.parametrize("tick_w", [0.0, 0.3])
def test_a_box_of_strokes_meeting_at_corners_has_no_junction(width: float, tick_w: float) -> None:
    # 口: a left side (perhaps overshooting the bottom by a tick), a top-and-right turn, a
    # bottom. Once the tick is pruned the skeleton is one closed loop: no junction on it, and
    # it is cut where the written strokes meet (top left: both start there; bottom right: both
    # end there; bottom left: down then level right, the bottom of a box)
    left = np.array([[60.0, 60.0], [60.0, 180.0 + tick_w * width]])
    turn = np.array([[60.0, 60.0], [180.0, 60.0], [180.0, 180.0]])
    bottom = np.array([[60.0, 180.0], [180.0, 180.0]])
    plan = _plan([left, turn, bottom], width)
    assert len(_junctions(plan)) == 0
    assert len(plan.strokes) == 3 and not any(s.closed for s in plan.strokes)
    truth = [densify(s) for s in (left, turn, bottom)]
    assert strokes_recovered(truth, [s.points for s in plan.strokes], width).all()
