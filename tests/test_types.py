"""Core types: JSON round-trip, elongation along outward tangents, pen-up travel."""

from __future__ import annotations

import json

import numpy as np
import pytest

from planners.types import DrawingPlan, Junction, Stroke
from robodraw_core.errors import InputError


def _plan() -> DrawingPlan:
    s0 = Stroke(id=0, points=[[10, 10], [50, 10]], z_mm=-0.3, start_node=0, end_node=1)
    s1 = Stroke(id=1, points=[[50, 20], [50, 60]], z_mm=0.0, start_node=1, end_node=2,
                start_tangent=[0, -1])
    j = [Junction(0, [10, 10], 2.0, "free_end", [(0, "start")]),
         Junction(1, [50, 15], 3.0, "junction", [(0, "end"), (1, "start")]),
         Junction(2, [50, 60], 2.0, "free_end", [(1, "end")])]
    return DrawingPlan(image_shape=(80, 80), px_per_mm=2.0, strokes=[s0, s1], junctions=j)


def test_round_trip_preserves_plan(tmp_path):
    plan = _plan()
    plan.elongate_node(1, 3.0)
    plan.z_offset_mm = -0.6
    path = tmp_path / "plan.json"
    plan.save(path)
    back = DrawingPlan.load(path)
    assert back.to_dict() == plan.to_dict()
    assert back.elongation_px == {(0, "end"): 3.0, (1, "start"): 3.0}


def test_elongation_follows_outward_tangent_and_z_offset_adds():
    plan = _plan()
    plan.elongate_node(1, 4.0)
    plan.z_offset_mm = -0.5
    t0, t1 = plan.trajectories()
    np.testing.assert_allclose(t0.points[-1], [54, 10])  # chord direction +x
    np.testing.assert_allclose(t1.points[0], [50, 16])  # stored tangent (0, -1)
    np.testing.assert_allclose(t0.z_mm, -0.8)
    assert len(t1.z_mm) == len(t1.points)


def test_elongation_never_negative():
    plan = _plan()
    plan.elongate(0, "end", -5.0)
    assert plan.elongation_px[(0, "end")] == 0.0


def test_pen_up_is_plain_distance():
    assert _plan().pen_up_px() == pytest.approx(10.0)


def test_reversed_swaps_nodes_and_tangents():
    s = _plan().strokes[1].reversed()
    assert (s.start_node, s.end_node) == (2, 1)
    np.testing.assert_allclose(s.end_tangent, [0, -1])


def test_malformed_plan_names_the_file(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text("{not json")
    with pytest.raises(InputError, match="bad.json: malformed JSON"):
        DrawingPlan.load(p)
    p.write_text(json.dumps({"strokes": []}))
    with pytest.raises(InputError, match="bad.json: malformed plan"):
        DrawingPlan.load(p)
