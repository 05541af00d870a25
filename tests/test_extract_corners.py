"""Corners both ways (``planners.extract_corners``), from drawings made here: an overhang at a
box's corner is a junction and not a tick, a tick on a curve is still pruned, an L where two
written strokes meet is two strokes, and a turn or a hook inside one written stroke is one."""

from __future__ import annotations

import numpy as np
import pytest

from planners.extract import ExtractConfig, extract_plan
from planners.ground_truth import densify, render, strokes_recovered, true_junctions
from planners.types import Drawing, DrawingPlan

L, R, T, B = 60.0, 180.0, 50.0, 190.0


def _plan(strokes: list[np.ndarray], width: float, config: ExtractConfig | None = None,
          size: int = 240) -> DrawingPlan:
    return extract_plan(Drawing(ink=render([densify(s) for s in strokes], (size, size),
                                           width) < 128), config)


def _junctions(plan: DrawingPlan) -> np.ndarray:
    return np.array([j.xy for j in plan.junctions if j.kind == "junction"]).reshape(-1, 2)


def _box(width: float, over: float) -> list[np.ndarray]:
    """Four written strokes; the bottom runs ``over`` line widths past the right vertical and
    the left vertical as far below the bottom (how a brush closes a box)."""
    return [np.array([[L, T], [L, B + over * width]]),  # left vertical, runs on below
            np.array([[L, T], [R, T]]),  # top
            np.array([[R, T], [R, B]]),  # right vertical
            np.array([[L, B], [R + over * width, B]])]  # bottom, past the right vertical


@pytest.mark.parametrize("width", [5.0, 8.0, 10.0])
def test_a_box_closed_by_overhangs_keeps_its_strokes_with_two_corner_junctions(
        width: float) -> None:
    box = _box(width, 1.0)
    plan = _plan(box, width)
    ex = [s.points for s in plan.strokes]
    j = _junctions(plan)
    # a junction at each overhanging corner, nowhere else
    assert len(j) == 2
    for corner in ((L, B), (R, B)):
        assert np.linalg.norm(j - corner, axis=1).min() < 1.5 * width
    assert len(true_junctions([densify(s) for s in box], width)) == 2  # the truth agrees
    # the left vertical and the bottom are each one stroke of their own (not an L bend)
    whole = strokes_recovered([densify(s) for s in box], ex, width)
    assert whole[0] and whole[3]
    # top and right vertical: both whole, or the one written turn of a 横折 (a plain L at the
    # top right is what a 横折 looks like): four or three strokes, as written
    assert (whole[1] and whole[2]) or strokes_recovered(
        [densify(np.vstack([box[1], box[2]]))], ex, width)[0]
    assert len(plan.strokes) in (3, 4)


def test_without_the_overhang_rule_the_box_loses_its_corners() -> None:
    # the rule is what makes the case above pass: pruned as ticks, the overhangs leave L bends
    off = ExtractConfig(overhang_min_factor=0.0)
    assert len(_junctions(_plan(_box(8.0, 1.0), 8.0, off))) == 0
    assert len(_junctions(_plan(_box(8.0, 1.0), 8.0))) == 2


def test_a_tick_on_a_curve_is_still_pruned() -> None:
    # an arc with a short tick sticking out of it (one line width): no junction, one stroke
    w = 8.0
    t = np.linspace(np.pi * 0.15, np.pi * 0.85, 120)
    arc = np.stack([120 + 90 * np.cos(t), 200 - 90 * np.sin(t)], axis=1)
    top = arc[60]
    tick = np.array([top, top + [0.0, -1.0 * w]])
    plan = _plan([arc, tick], w)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    assert strokes_recovered([densify(arc)], [plan.strokes[0].points], w).all()


@pytest.mark.parametrize("shape", ["top_left", "bottom_right", "roof"])
def test_an_l_where_two_written_strokes_meet_is_two_strokes(shape: str) -> None:
    w = 8.0
    if shape == "top_left":  # both start at the corner: a vertical down, a horizontal right
        strokes = [np.array([[L, T], [L, B]]), np.array([[L, T], [R, T]])]
    elif shape == "bottom_right":  # both end at the corner
        strokes = [np.array([[R, T], [R, B]]), np.array([[L, B], [R, B]])]
    else:  # 人's top: a 撇 and a 捺 both leave the apex downwards
        strokes = [np.array([[120.0, 40.0], [50.0, 200.0]]),
                   np.array([[120.0, 40.0], [190.0, 200.0]])]
    plan = _plan(strokes, w)
    assert len(plan.strokes) == 2 and len(_junctions(plan)) == 0
    assert strokes_recovered([densify(s) for s in strokes],
                             [s.points for s in plan.strokes], w).all()


@pytest.mark.parametrize("shape", ["heng_zhe", "shu_ti", "heng_pie", "hook"])
@pytest.mark.parametrize("width", [5.0, 9.0])
def test_a_turn_inside_one_written_stroke_is_one_stroke(shape: str, width: float) -> None:
    one = {
        "heng_zhe": [[L, T], [R, T], [R, B]],  # the top right of a box: right, then down
        "shu_ti": [[L, T], [L, B], [L + 60.0, B - 35.0]],  # down, then rising right (提)
        "heng_pie": [[L, T], [R, T], [L + 20.0, B]],  # right, then down-left (又)
        "hook": [[120.0, 30.0], [120.0, 190.0], [95.0, 168.0]],  # 亅
    }[shape]
    stroke = np.array(one)
    plan = _plan([stroke], width)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    if shape != "hook":  # a thin hook's sharp fold is smoothed: test_extract_cases covers it
        assert strokes_recovered([densify(stroke)], [plan.strokes[0].points], width).all()
