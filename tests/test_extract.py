"""Stroke extraction on synthetic shapes with known answers (thesis §3.1–3.5)."""

from __future__ import annotations

import numpy as np
import pytest

from planners.extract import ExtractConfig, extract_plan, skeleton_strokes
from planners.ground_truth import (
    SHAPES,
    add_noise,
    junction_recall,
    render,
    shape,
    strokes_recovered,
)
from planners.types import Drawing, DrawingPlan


def _junctions(plan: DrawingPlan) -> np.ndarray:
    return np.array([j.xy for j in plan.junctions if j.kind == "junction"]).reshape(-1, 2)


@pytest.mark.parametrize("name", SHAPES)
@pytest.mark.parametrize("noisy", [False, True])
def test_shapes_give_the_known_strokes_and_junctions(name: str, noisy: bool) -> None:
    sd = shape(name)
    gray = add_noise(sd.gray, np.random.default_rng(3)) if noisy else sd.gray
    if noisy:
        assert (gray != sd.gray).sum() > 40  # the noise is really there
    plan = extract_plan(Drawing(ink=gray < 128))
    assert len(plan.strokes) == sd.expect["strokes"]
    assert len(_junctions(plan)) == sd.expect["junctions"]
    assert sum(s.closed for s in plan.strokes) == sd.expect.get("closed", 0)
    assert strokes_recovered(sd.strokes, [s.points for s in plan.strokes], sd.width).all()
    rec, prec = junction_recall(sd.junctions, _junctions(plan), sd.width)
    assert rec == 1.0 and prec == 1.0


def test_cross_reconnects_straight_through_the_junction() -> None:
    sd = shape("cross")
    plan = extract_plan(sd.drawing())
    j = next(j for j in plan.junctions if j.kind == "junction")
    assert np.linalg.norm(j.xy - 80) < 2 and 3 < j.radius < 9
    assert j.ends == []  # both strokes pass through: no stroke ends here
    assert sorted(plan.meta["junction_through"][str(j.id)]) == [0, 1]
    for s in plan.strokes:
        d = s.end - s.start
        assert min(abs(d[0]), abs(d[1])) < 2.5  # one straight stroke, not a bend
        assert s.length_px > 100


def test_tee_has_a_through_stroke_and_an_ending_stroke_that_reaches_it() -> None:
    sd = shape("tee")
    plan = extract_plan(sd.drawing())
    j = next(j for j in plan.junctions if j.kind == "junction")
    assert len(j.ends) == 1
    sid, which = j.ends[0]
    stem = plan.stroke_by_id(sid)
    end_xy = stem.start if which == "start" else stem.end
    assert np.linalg.norm(end_xy - j.xy) < 1.0  # joined to the junction centre
    # the stem's outward tangent at the junction points up, into the bar
    t = stem.outward_tangent(which)
    assert t[1] < -0.95
    assert (stem.start_node if which == "start" else stem.end_node) == j.id


def test_every_stroke_end_is_a_node_and_free_ends_list_one_end() -> None:
    for name in ("tee", "wye", "star", "parallel"):
        plan = extract_plan(shape(name).drawing())
        seen = set()
        for j in plan.junctions:
            if j.kind == "free_end":
                assert len(j.ends) == 1
                sid, which = j.ends[0]
                s = plan.stroke_by_id(sid)
                p = s.start if which == "start" else s.end
                assert np.linalg.norm(p - j.xy) < 1e-6
                assert 2.0 <= j.radius <= 5.0  # about half the 8 px line
            for e in j.ends:
                assert e not in seen
                seen.add(e)
        for s in plan.strokes:
            if not s.closed:
                assert (s.id, "start") in seen and (s.id, "end") in seen
                assert plan.junction_by_id(s.start_node) is not None


def test_free_end_tangents_point_outward() -> None:
    plan = extract_plan(shape("cross").drawing())
    for s in plan.strokes:
        for which in ("start", "end"):
            p = s.start if which == "start" else s.end
            t = s.outward_tangent(which)
            assert abs(np.linalg.norm(t) - 1) < 1e-9
            assert np.dot(t, p - 80) > 0.99 * np.linalg.norm(p - 80)


def test_thesis_threshold_misses_a_gentle_continuation_that_the_default_keeps() -> None:
    # a trunk bending 20° into its branch: below 30°, above the thesis's 10°
    size, w = 200, 8.0
    a = np.radians(20)
    trunk = np.array([[100, 190], [100, 100]], float)
    cont = np.array([[100, 100], [100 + 80 * np.sin(a), 100 - 80 * np.cos(a)]])
    side = np.array([[100, 100], [30, 50]], float)
    gray = render([np.vstack([trunk, cont[1:]]), side], (size, size), w)
    d = Drawing(ink=gray < 128)
    strict = extract_plan(d, ExtractConfig(theta_thre_deg=10.0, pairing="rules"))
    default = extract_plan(d)
    assert len(strict.strokes) == 3 and len(default.strokes) == 2  # 20° deflection
    longest = max(default.strokes, key=lambda s: s.length_px)
    assert longest.length_px > 150


def test_l_corner_is_one_stroke_and_loop_is_closed() -> None:
    ell = extract_plan(shape("ell").drawing())
    assert len(ell.strokes) == 1 and not ell.strokes[0].closed
    assert [j.kind for j in ell.junctions] == ["free_end", "free_end"]
    loop = extract_plan(shape("loop").drawing())
    (s,) = loop.strokes
    assert s.closed and np.allclose(s.start, s.end) and s.start_node is None
    r = np.linalg.norm(s.points - 80, axis=1)
    assert np.all(np.abs(r - 0.32 * 160) < 2.0)


def test_widths_ids_and_determinism() -> None:
    d = shape("star").drawing()
    a, b = extract_plan(d), extract_plan(d)
    assert a.to_dict() == b.to_dict()
    assert [s.id for s in a.strokes] == list(range(len(a.strokes)))
    for s in a.strokes:
        assert 6.0 <= s.width_px <= 10.0  # rendered 8 px wide


def test_naive_baseline_splits_crossed_strokes() -> None:
    sd = shape("star")
    naive = skeleton_strokes(sd.drawing())
    assert not strokes_recovered(sd.strokes, naive, sd.width).any()
    plan = extract_plan(sd.drawing())
    assert strokes_recovered(sd.strokes, [s.points for s in plan.strokes], sd.width).all()


def test_plan_round_trips_through_json() -> None:
    plan = extract_plan(shape("tee").drawing())
    back = DrawingPlan.from_dict(plan.to_dict())
    assert back.to_dict() == plan.to_dict()


def test_kanji_corpus_item_recovers_its_strokes() -> None:
    from planners.ground_truth import kanji_drawing

    try:
        sd = kanji_drawing("十", size=290, width=5.0)
    except FileNotFoundError:
        pytest.skip("kanjivg not installed")
    plan = extract_plan(sd.drawing())
    assert len(plan.strokes) == 2
    assert strokes_recovered(sd.strokes, [s.points for s in plan.strokes], sd.width).all()
    assert junction_recall(sd.junctions, _junctions(plan), sd.width)[0] == 1.0


def test_arrow_head_keeps_the_shaft_whole_and_no_sharp_turn_is_joined() -> None:
    shaft = np.array([[20, 100], [170, 100]], float)
    barb1 = np.array([[170, 100], [130, 75]], float)
    barb2 = np.array([[170, 100], [130, 125]], float)
    d = Drawing(ink=render([shaft, barb1, barb2], (200, 200), 6.0) < 128)
    plan = extract_plan(d)
    assert len(plan.strokes) == 3
    (j,) = [j for j in plan.junctions if j.kind == "junction"]
    assert len(j.ends) == 3 and np.linalg.norm(j.xy - (170, 100)) < 6
    assert strokes_recovered([shaft, barb1, barb2], [s.points for s in plan.strokes], 6.0).all()
    # the thesis's undirected slopes would call the two barbs (±32°) 64° apart; directed
    # tangents see the 116° turn between them, so even a wide threshold keeps them apart
    assert len(extract_plan(d, ExtractConfig(theta_thre_deg=100)).strokes) == 3
