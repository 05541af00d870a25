"""Corners both ways (``planners.extract_corners``), from drawings made here: an overhang at a
box's corner is a junction and not a tick, a tick on a curve is still pruned, an L where two
written strokes meet is two strokes, and a turn or a hook inside one written stroke is one."""

from __future__ import annotations

import cv2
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


def _drawn_width(width: float) -> float:
    """The width of a line as ``render`` draws it (anti-aliased, wider than its nominal
    width): what "one line width" past a stroke means in the drawing."""
    ink = render([np.array([[20.0, 50.0], [200.0, 50.0]])], (100, 240), width) < 128
    return float(ink[:, 100].sum())


def _box(width: float, over: float) -> list[np.ndarray]:
    """Four written strokes; the top and the bottom run ``over`` drawn line widths past the
    right vertical (how a brush closes a box whose right side is a stroke of its own)."""
    o = over * _drawn_width(width)
    return [np.array([[L, T], [L, B]]),  # left vertical
            np.array([[L, T], [R + o, T]]),  # top, past the right vertical
            np.array([[R, T], [R, B]]),  # right vertical
            np.array([[L, B], [R + o, B]])]  # bottom, past the right vertical


def _box_3(width: float, over: float) -> list[np.ndarray]:
    """A 口 as written, 3 strokes: the bottom runs ``over`` drawn widths past the 横折's
    vertical and the left vertical as far below the bottom."""
    o = over * _drawn_width(width)
    return [np.array([[L, T], [L, B + o]]),  # left vertical, runs on below
            np.array([[L, T], [R, T], [R, B]]),  # 横折: the top and the right side
            np.array([[L, B], [R + o, B]])]  # bottom, past the right vertical


def _assert_strokes_and_corner_junctions(box: list[np.ndarray], width: float, n_strokes: int,
                                         corners: tuple[tuple[float, float], ...]) -> None:
    """Exactly ``n_strokes`` strokes, each drawn one recovered whole, and a junction at each
    of ``corners`` and nowhere else."""
    plan = _plan(box, width)
    assert len(plan.strokes) == n_strokes
    assert strokes_recovered([densify(s) for s in box], [s.points for s in plan.strokes],
                             width).all()
    j = _junctions(plan)
    assert len(j) == len(corners)
    for corner in corners:
        assert np.linalg.norm(j - corner, axis=1).min() < 1.5 * width


@pytest.mark.parametrize("width", [3.5, 5.0, 8.0, 10.0, 12.0])
def test_a_box_whose_bottom_overhangs_its_right_side_is_four_strokes_with_two_junctions(
        width: float) -> None:
    # the bottom overhangs the right vertical by one line width, and so does the top: the
    # right vertical is a stroke of its own (an L there would be a 横折, one stroke); the
    # left corners are Ls of two strokes (both leave the top left; down, then right)
    box = _box(width, 1.0)
    _assert_strokes_and_corner_junctions(box, width, 4, ((R, T), (R, B)))
    assert len(true_junctions([densify(s) for s in box], width)) == 2  # the truth agrees


@pytest.mark.parametrize("width", [5.0, 8.0, 10.0])
def test_a_box_written_with_a_heng_zhe_is_three_strokes_with_two_junctions(
        width: float) -> None:
    # overhangs at the bottom corners, a plain L at the top right: that L is a 横折 (right,
    # then down: one pen path), so the top and the right side are one stroke, as written
    _assert_strokes_and_corner_junctions(_box_3(width, 1.0), width, 3, ((L, B), (R, B)))


def test_without_the_overhang_rules_the_box_loses_its_corners() -> None:
    # the rules are what make the case above pass: pruned as ticks (or, at the 横折-like top
    # right, as the brush's shoulder), the overhangs leave L bends
    assert len(_junctions(_plan(_box(8.0, 1.0), 8.0, ExtractConfig(overhang_min_factor=0.0)))) \
        == 0
    # (ink run on past a pen's corner along one arm splits it too: off as well)
    turn_off = _plan(_box(8.0, 1.0), 8.0, ExtractConfig(overhang_turn_factor=0.0,
                                                        corner_run_factor=0.0))
    assert len(_junctions(turn_off)) == 1 and len(turn_off.strokes) == 3
    assert len(_junctions(_plan(_box(8.0, 1.0), 8.0))) == 2


@pytest.mark.parametrize("width", [5.0, 8.0, 10.0])
def test_a_shoulder_at_a_turn_is_no_overhang(width: float) -> None:
    # a 横折 whose pressed shoulder bulges out past the corner, ink wider than the line: no
    # line runs on there, so it is pruned: one stroke, no junction (taken for a run-on line
    # it would make a junction, as it does with no limit on the bulge)
    stroke = np.array([[L, T], [R, T], [R, B]])
    gray = render([densify(stroke)], (240, 240), width)
    cv2.circle(gray, (int(round(R + 1.2 * width)), int(T)), int(round(1.1 * width)), 0, -1)
    plan = extract_plan(Drawing(ink=gray < 128))
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    loose = extract_plan(Drawing(ink=gray < 128), ExtractConfig(overhang_turn_bulge=10.0))
    assert len(_junctions(loose)) == 1


@pytest.mark.parametrize("width", [4.0, 6.0, 8.0, 10.0])
def test_strokes_crossing_at_their_ends_are_two_even_where_one_pen_could_turn(
        width: float) -> None:
    # the top runs past the right vertical and the vertical starts above the top: ink runs
    # on past the corner along both arms, which no turn of one stroke makes (a 横折 has at
    # most one shoulder): two strokes and a junction, as the truth says
    o = 0.8 * _drawn_width(width)
    top, right = np.array([[L, T], [R + o, T]]), np.array([[R, T - o], [R, B]])
    plan = _plan([top, right], width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(top), densify(right)], [s.points for s in plan.strokes],
                             width).all()
    j = _junctions(plan)
    assert len(j) == 1 and np.linalg.norm(j[0] - (R, T)) < 1.5 * width
    assert len(true_junctions([densify(top), densify(right)], width)) == 1
    # read as a turn, the corner is walked round: one stroke (without the rule for ink run on
    # along one arm of a pen's corner, too)
    assert len(_plan([top, right], width, ExtractConfig(corner_cross_factor=0.0,
                                                        corner_run_factor=0.0)).strokes) == 1


@pytest.mark.parametrize("width", [4.0, 6.0, 8.0, 10.0])
def test_an_end_run_past_the_start_of_the_next_stroke_makes_two_strokes(width: float) -> None:
    # a 横 run a little past where a vertical starts below it, drawn with one pen width. One
    # pen path could turn there (a 横折 is one stroke), but a pen's turn has a round outside
    # and this corner has ink run on along one arm, as wide as the line: two strokes
    o = 0.45 * _drawn_width(width)
    heng, shu = np.array([[L, T], [R + o, T]]), np.array([[R, T], [R, B]])
    plan = _plan([heng, shu], width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(heng), densify(shu)], [s.points for s in plan.strokes],
                             width).all()
    assert len(_plan([heng, shu], width, ExtractConfig(corner_run_factor=0.0)).strokes) == 1
    # the same corner drawn by a brush (the line's width varies along it) is a turn
    brush = render([densify(heng)], (240, 240), width)
    for k, p in enumerate(densify(shu)):
        r = width * (0.5 + 0.5 * k / len(densify(shu)))
        cv2.circle(brush, (int(round(p[0])), int(round(p[1]))), int(round(r)), 0, -1)
    assert len(extract_plan(Drawing(ink=brush < 128)).strokes) == 1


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


@pytest.mark.parametrize("shape", ["heng_zhe", "shu_ti", "heng_pie", "hook", "pie_zhe"])
@pytest.mark.parametrize("width", [5.0, 9.0])
def test_a_turn_inside_one_written_stroke_is_one_stroke(shape: str, width: float) -> None:
    one = {
        "heng_zhe": [[L, T], [R, T], [R, B]],  # the top right of a box: right, then down
        "shu_ti": [[L, T], [L, B], [L + 60.0, B - 35.0]],  # down, then rising right (提)
        "heng_pie": [[L, T], [R, T], [L + 20.0, B]],  # right, then down-left (又)
        "hook": [[120.0, 30.0], [120.0, 190.0], [95.0, 168.0]],  # 亅
        # down-left, then right (ム's 撇折): no box's side slants in, so no bottom-left cut
        "pie_zhe": [[130.0, 40.0], [70.0, 170.0], [190.0, 160.0]],
    }[shape]
    stroke = np.array(one)
    plan = _plan([stroke], width)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    if shape != "hook":  # a thin hook's sharp fold is smoothed: test_extract_cases covers it
        assert strokes_recovered([densify(stroke)], [plan.strokes[0].points], width).all()


@pytest.mark.parametrize("shape", ["shu_zhe", "kan", "fang"])
@pytest.mark.parametrize("width", [5.0, 9.0])
def test_a_shu_zhe_whose_arm_runs_out_free_stays_one_stroke_where_a_box_would_be_cut(
        shape: str, width: float) -> None:
    # down, then level to the right: a box's bottom left (two strokes) only where both arms
    # lead on to another corner or a junction; 竖折 alone, 凵 (its top free) and 匚 (its foot
    # free) keep the 竖折 one stroke
    shu_zhe = np.array([[L, T], [L, B], [R, B]])
    strokes = {"shu_zhe": [shu_zhe],
               "kan": [shu_zhe, np.array([[R, T], [R, B]])],
               "fang": [np.array([[L, T], [R, T]]), shu_zhe]}[shape]
    plan = _plan(strokes, width)
    assert len(plan.strokes) == len(strokes) and len(_junctions(plan)) == 0
    assert strokes_recovered([densify(s) for s in strokes],
                             [s.points for s in plan.strokes], width).all()
    # the same corner closing a box is cut: 口 as written (竖, 横折, 横) is three strokes
    box = _box_3(width, 0.0)
    plan = _plan(box, width)
    assert len(plan.strokes) == 3
    assert strokes_recovered([densify(s) for s in box], [s.points for s in plan.strokes],
                             width).all()


@pytest.mark.parametrize("width", [5.0, 7.0, 9.0])
def test_a_long_hook_rising_to_the_left_is_one_stroke_with_its_vertical(width: float) -> None:
    # 寸's 竖钩 as the hanzi medians draw it: down from the 横 that crosses it, then a long
    # hook out to the left, rising: no pen path of the order rules turns there (the hook is
    # the one end written against them), and yet it is one written stroke
    heng = np.array([[40.0, 60.0], [200.0, 60.0]])
    rise = np.tan(np.radians(18.0)) * 70.0
    gou = np.array([[150.0, 30.0], [150.0, 200.0], [80.0, 200.0 - rise]])
    plan = _plan([heng, gou], width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(heng), densify(gou)], [s.points for s in plan.strokes],
                             width).all()
    # without the rule the hook is cut off as a stroke of its own
    assert len(_plan([heng, gou], width, ExtractConfig(corner_hook_rise_deg=0.0)).strokes) == 3


@pytest.mark.parametrize("width", [5.0, 9.0])
def test_a_heng_run_into_a_boxs_bottom_right_corner_is_still_two_strokes(width: float) -> None:
    # the same corner with the arm to the left falling as it goes left (a 横 rises to the
    # right): the bottom of a box meeting its right side, two written strokes
    fall = np.tan(np.radians(6.0)) * (R - L)
    strokes = [np.array([[R, T], [R, B]]), np.array([[L, B + fall], [R, B]])]
    plan = _plan(strokes, width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(s) for s in strokes], [s.points for s in plan.strokes],
                             width).all()


def _tail(width: float) -> list[np.ndarray]:
    """A vertical that runs on below the horizontal starting from it and curls up to the right
    in a short exit tail (how the hanzi medians end), and that horizontal."""
    h = 150.0
    vert = np.array([[80.0, 40.0], [80.0, h + 1.8 * width], [80.0 + 2.4 * width, h + 1.4 * width]])
    return [vert, np.array([[80.0 - 0.5 * width, h], [200.0, h - 3.0]])]


@pytest.mark.parametrize("width", [6.0, 8.0, 10.0])
def test_a_stroke_keeps_its_exit_tail_past_the_stroke_it_meets(width: float) -> None:
    # the tail is a short free-end arm left unpaired at the junction (it bends too far for
    # Eqn 3.5): it is the vertical's own end, not a third stroke
    strokes = _tail(width)
    plan = _plan(strokes, width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(s) for s in strokes], [s.points for s in plan.strokes],
                             width).all()
    off = _plan(strokes, width, ExtractConfig(tail_stub_factor=0.0))
    assert len(off.strokes) == 3  # without the rule the tail is a stroke of its own


@pytest.mark.parametrize("width", [5.0, 7.0, 9.0])
def test_a_stroke_keeps_its_entry_kink_at_the_junction_it_starts_from(width: float) -> None:
    # 斤's vertical: its median starts with a short kink in from the upper left, at the
    # junction where a 撇 from the upper right ends; the pen comes down the kink and on down
    # the vertical, so the kink is the vertical's own start, not a third stroke
    vert = np.array([[120.0 - 2.0 * width, 70.0 - 1.6 * width], [120.0, 70.0], [120.0, 220.0]])
    d = np.array([-70.0, 30.0]) / np.hypot(70.0, 30.0)
    pie = np.array([[200.0, 35.0], np.array([120.0, 70.0]) + d * 0.8 * width])
    plan = _plan([vert, pie], width)
    assert len(plan.strokes) == 2
    assert strokes_recovered([densify(vert), densify(pie)], [s.points for s in plan.strokes],
                             width).all()
    assert len(_plan([vert, pie], width, ExtractConfig(tail_stub_factor=0.0)).strokes) == 3


@pytest.mark.parametrize("width", [6.0, 8.0, 10.0])
def test_a_short_stroke_leaving_a_junction_is_no_tail(width: float) -> None:
    # a stem with a 撇 and a short 点 both leaving its junction downwards, both unpaired,
    # the 点 short enough for a tail; no pen path arrives along the 撇 (it would rise to the
    # right), so the 点 stays a stroke of its own (without that condition it is joined)
    stem = np.array([[124.0, 20.0], [124.0, 220.0]])
    pie = np.array([[124.0, 70.0], [60.0, 200.0]])
    dian = np.array([[124.0, 70.0], [124.0 + 2.0 * width, 70.0 + 1.8 * width]])
    plan = _plan([stem, pie, dian], width)
    assert len(plan.strokes) == 3
    assert strokes_recovered([densify(s) for s in (stem, pie, dian)],
                             [s.points for s in plan.strokes], width).all()


@pytest.mark.parametrize("char", ["林", "米"])
def test_junctions_of_one_region_further_apart_than_the_truth_merges_are_reported_apart(
        char: str) -> None:
    # the crossing of 木 and the 撇 and 捺 leaving the stem below it: on these renderings
    # (blur, wobble, run-on ends) their MIC discs chain into one region, while the branch
    # points lie further apart than 1.5 line widths, the distance the truth merges within
    from planners.extract_corpus import split_corpus
    from planners.ground_truth import junction_recall

    sd = split_corpus("tune", chars=char)[0]
    found = {}
    for name, cfg in (("split", ExtractConfig()), ("one", ExtractConfig(junction_split_factor=0))):
        plan = extract_plan(sd.drawing(), cfg)
        found[name] = (_junctions(plan), [s.points for s in plan.strokes])
    rec, prec = junction_recall(sd.junctions, found["split"][0], sd.width)
    assert rec == 1.0 and prec == 1.0
    assert junction_recall(sd.junctions, found["one"][0], sd.width)[0] < 1.0
    # the strokes are the same whole ones either way: only the nodes are split
    w = sd.stroke_widths
    assert (strokes_recovered(sd.strokes, found["split"][1], w)
            == strokes_recovered(sd.strokes, found["one"][1], w)).all()


def _brush(strokes: list[tuple[list[list[float]], list[float]]], size: int = 240) -> np.ndarray:
    """Ink of strokes drawn as a brush draws them: discs along each median whose diameter
    runs linearly between the widths given at its points (a line that widens and thins)."""
    yy, xx = np.mgrid[0:size, 0:size]
    ink = np.zeros((size, size), bool)
    for pts, widths in strokes:
        p = np.asarray(pts, float)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        u = np.arange(0.0, s[-1] + 0.25, 0.5)
        for x, y, d in zip(np.interp(u, s, p[:, 0]), np.interp(u, s, p[:, 1]),
                           np.interp(u, s, widths)):
            ink |= (xx - x) ** 2 + (yy - y) ** 2 <= (d / 2) ** 2
    return ink


def _hook(width: float) -> tuple[list[list[float]], list[float]]:
    """A brush stroke running right and turning up into a short hook at (175, 150)."""
    return ([[40.0, 150.0], [175.0, 150.0], [177.0, 150.0 - 3.2 * width]],
            [0.9 * width, 1.1 * width, 0.5 * width])


@pytest.mark.parametrize("width", [12.0, 14.0, 16.0, 20.0])
def test_a_brush_blob_at_a_hooks_corner_is_no_junction(width: float) -> None:
    # the brush presses a knob of ink into the corner of its hook: the knob's skeleton stub
    # runs on past the corner as an overhang would, but it stops in the knob's fat middle: a
    # blob, pruned, one stroke and no junction (taken for an overhang it made one)
    yy, xx = np.mgrid[0:240, 0:240]
    c = (175.0 + 0.5 * width * np.cos(np.radians(35.0)),
         150.0 + 0.5 * width * np.sin(np.radians(35.0)))
    ink = _brush([_hook(width)]) | ((xx - c[0]) ** 2 + (yy - c[1]) ** 2 <= (0.75 * width) ** 2)
    plan = extract_plan(Drawing(ink=ink))
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    assert len(_junctions(extract_plan(Drawing(ink=ink), ExtractConfig(overhang_blob_tip=0.0)))) \
        == 1


@pytest.mark.parametrize("width", [12.0, 14.0, 16.0, 20.0])
def test_a_brush_line_run_on_past_the_same_corner_is_still_a_junction(width: float) -> None:
    # as far past the corner as the knob above, but a line that thins to its tip, as a brush
    # runs a stroke on past the one it crosses: an overhang, a junction at the corner
    run = ([[175.0, 150.0], [175.0 + 1.4 * width, 150.0]], [1.1 * width, 0.2 * width])
    j = _junctions(extract_plan(Drawing(ink=_brush([_hook(width), run]))))
    assert len(j) == 1 and np.linalg.norm(j[0] - (175.0, 150.0)) < width
