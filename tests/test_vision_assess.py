"""Assessment on hand-made cases: a drawing against itself, a thinner/thicker copy, gaps."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from planners.types import DrawingPlan, Junction, Stroke
from robodraw_core.errors import InputError
from robodraw_env.vision.assess import AssessConfig, assess, branch_points

S = 400


def t_plan() -> DrawingPlan:
    """A T (bar + stem meeting at node 0) and a separate plus sign (node 10)."""
    strokes = [Stroke(0, [[100, 100], [200, 100]], start_node=1, end_node=0),
               Stroke(1, [[200, 100], [300, 100]], start_node=0, end_node=2),
               Stroke(2, [[200, 100], [200, 250]], start_node=0, end_node=3),
               Stroke(3, [[100, 320], [300, 320]], start_node=11, end_node=12),
               Stroke(4, [[200, 270], [200, 370]], start_node=13, end_node=14)]
    nodes = [Junction(0, [200, 100], 4.5, "junction", [(0, "end"), (1, "start"), (2, "start")]),
             Junction(1, [100, 100], 4.5, "free_end", [(0, "start")]),
             Junction(2, [300, 100], 4.5, "free_end", [(1, "end")]),
             Junction(3, [200, 250], 4.5, "free_end", [(2, "end")]),
             Junction(10, [200, 320], 4.5, "junction", [(3, "start"), (3, "end"), (4, "start"), (4, "end")]),
             Junction(11, [100, 320], 4.5, "free_end", [(3, "start")]),
             Junction(12, [300, 320], 4.5, "free_end", [(3, "end")]),
             Junction(13, [200, 270], 4.5, "free_end", [(4, "start")]),
             Junction(14, [200, 370], 4.5, "free_end", [(4, "end")])]
    # the plus is two strokes crossing; node 10 lists the arms that meet there
    return DrawingPlan((S, S), 1 / 0.3, strokes, nodes)


def draw(width: int, stem_gap: int = 0, stem_short: int = 0, plus_arm_gap: int = 0) -> np.ndarray:
    m = np.zeros((S, S), np.uint8)
    cv2.line(m, (100, 100), (300, 100), 1, width)
    cv2.line(m, (200, 100 + stem_gap), (200, 250 - stem_short), 1, width)
    cv2.line(m, (100, 320), (300, 320), 1, width)
    cv2.line(m, (200, 270), (200, 320 - plus_arm_gap), 1, width)
    cv2.line(m, (200, 320 + (plus_arm_gap and 1)), (200, 370), 1, width)
    return m.astype(bool)


TARGET = draw(8)


def test_drawing_against_itself():
    a = assess(TARGET, TARGET, t_plan())
    assert a.O_r == 0 and a.R_o == 0 and a.iou == 1.0 and a.f1 == 1.0
    assert a.junction_connected == {0: True, 10: True}
    assert all(a.end_covered.values()) and set(a.end_covered) == {
        (0, "start"), (1, "end"), (2, "end"), (3, "start"), (3, "end"), (4, "start"), (4, "end")}
    assert all(v == 0.0 for v in a.end_gap_px.values())
    assert a.width_px == pytest.approx(a.target_width_px) and abs(a.width_px - 9) <= 1
    assert not a.too_thin and not a.too_thick and a.accepted and a.reasons == []


def test_thinner_copy_is_too_thin_and_thicker_too_thick():
    thin = assess(TARGET, draw(3), t_plan())
    assert thin.O_r == 0 and thin.R_o > 0 and thin.too_thin and not thin.accepted
    assert thin.width_px < thin.target_width_px - 3
    thick = assess(TARGET, draw(22), t_plan())
    assert thick.R_o == 0 and thick.too_thick and not thick.accepted
    assert thick.width_px > thick.target_width_px + 8
    # a slightly shifted copy of the right width lies inside the band
    shifted = np.roll(TARGET, 1, axis=1)
    ok = assess(TARGET, shifted, t_plan())
    assert not ok.too_thin and not ok.too_thick and ok.accepted


def test_junction_gap_is_detected_and_only_there():
    shifted = np.roll(draw(8, stem_gap=12), 1, axis=0)
    a = assess(TARGET, shifted, t_plan())
    assert a.junction_connected == {0: False, 10: True}
    assert not a.accepted and any("junctions not connected" in r for r in a.reasons)


def test_crossing_with_one_arm_cut_is_not_connected():
    # the plus still has a branch point (3 arms), but one arm does not reach the centre
    a = assess(TARGET, draw(8, plus_arm_gap=10), t_plan())
    assert a.junction_connected[10] is False
    relaxed = assess(TARGET, draw(8, plus_arm_gap=10), t_plan(), AssessConfig(check_all_arms=False))
    assert relaxed.junction_connected[10] is True  # the thesis's branch-point test alone


def test_short_stroke_end_reports_its_gap():
    a = assess(TARGET, draw(8, stem_short=20), t_plan())
    assert a.end_covered[(2, "end")] is False
    assert a.end_gap_px[(2, "end")] == pytest.approx(20, abs=1.5)
    assert a.end_covered[(0, "start")] and a.end_gap_px[(0, "start")] == 0.0
    # the thesis terminates on thickness + junctions; ends only when asked
    strict = assess(TARGET, draw(8, stem_short=20), t_plan(), AssessConfig(require_ends_covered=True))
    assert any("stroke ends not covered" in r for r in strict.reasons)


def test_to_dict_is_json_ready():
    d = assess(TARGET, draw(6, stem_short=10), t_plan()).to_dict()
    s = json.loads(json.dumps(d))
    assert s["end_covered"]["2:end"] is False and s["junctions_total"] == 2
    assert set(s) >= {"O_r", "R_o", "iou", "f1", "thickness_ratio", "accepted", "end_gap_px"}


def test_bad_input_is_specific():
    with pytest.raises(InputError, match="one shape"):
        assess(TARGET, TARGET[:-1], t_plan())
    p = t_plan()
    p.image_shape = (300, 300)
    with pytest.raises(InputError, match="image_shape"):
        assess(TARGET, TARGET, p)


def test_branch_points_of_a_plus_and_a_line():
    m = np.zeros((21, 21), bool)
    m[10, 2:19] = True
    assert not branch_points(m).any()
    m[2:19, 10] = True
    bp = np.argwhere(branch_points(m))
    assert len(bp) >= 1 and np.abs(bp - 10).max() <= 1


def test_lattice_with_open_junctions_through_the_camera():
    """End to end: camera view → rectify → ink mask → assess, on a 16-junction lattice."""
    from robodraw_env.vision.binarize import ink_mask
    from robodraw_env.vision.rectify import rectify, warp_to_reference
    from robodraw_env.vision.synthetic_views import lattice_plan, plan_ink, synthetic_view

    plan = lattice_plan()
    target = plan_ink(plan, 6.0)
    good = synthetic_view(plan_ink(plan, 7.0), np.random.default_rng(1))
    gapped = plan.copy()
    for s in gapped.strokes[::3]:  # every third stroke stops 14 px short of both its junctions
        u = (s.points[-1] - s.points[0]) / np.linalg.norm(s.points[-1] - s.points[0])
        s.points = np.array([s.points[0] + 14 * u, s.points[-1] - 14 * u])
    bad = synthetic_view(plan_ink(gapped, 7.0), np.random.default_rng(2))
    out = []
    for v in (good, bad):
        r = rectify(v.image, target, v.layout)
        out.append(assess(target, ink_mask(warp_to_reference(v.image, r.H, target.shape)), plan))
    a, b = out
    assert a.accepted and all(a.junction_connected.values()) and a.iou > 0.7
    assert abs(a.width_px - a.target_width_px) <= 2.5
    opened = {n.id for n in plan.junctions for sid, _ in n.ends if sid in {s.id for s in gapped.strokes[::3]}}
    assert {j for j, ok in b.junction_connected.items() if not ok} == opened
    assert not b.accepted
