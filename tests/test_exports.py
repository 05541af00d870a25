"""SVG preview and 5-axis G-code exports."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from planners.export_gcode import GcodeConfig, plan_to_gcode
from planners.export_svg import plan_to_svg
from planners.extract import extract_plan
from planners.ground_truth import shape
from planners.order import order_strokes
from planners.settings import PlannerConfig, default_config_path
from planners.types import DrawingPlan, Stroke
from robodraw_core.configio import from_dict, load_config, to_dict
from robodraw_core.errors import ConfigError

SVG = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def tee() -> tuple:
    sd = shape("tee")
    d = sd.drawing()
    return d, order_strokes(extract_plan(d), "best")


def test_svg_shows_strokes_order_marks_junctions_and_pen_up_moves(tee) -> None:
    d, plan = tee
    root = ET.fromstring(plan_to_svg(plan, d))
    assert root.get("width") == "160" and root.get("viewBox") == "0 0 160 160"
    n = len(plan.strokes)
    paths = [p for p in root.iter(f"{SVG}path") if p.find(f"{SVG}title") is not None]
    assert len(paths) == n
    colours = {p.get("stroke") for p in paths}
    assert len(colours) == n  # coloured by order
    numbers = sorted(int(t.text) for t in root.iter(f"{SVG}text"))
    assert numbers == list(range(1, n + 1))
    circles = list(root.iter(f"{SVG}circle"))
    junctions = [j for j in plan.junctions if j.kind == "junction"]
    assert len(circles) == len(junctions) + n  # junction circles + one start mark per stroke
    dashed = [g for g in root.iter(f"{SVG}g") if g.get("stroke-dasharray")]
    assert len(dashed) == 1 and len(list(dashed[0])) == n - 1
    assert any(i.get("{http://www.w3.org/1999/xlink}href", "").startswith("data:image/png;base64,")
               for i in root.iter(f"{SVG}image"))


def test_svg_without_drawing_and_with_a_single_point_stroke() -> None:
    plan = DrawingPlan((20, 30), 1.0, [Stroke(0, [[5, 5]]), Stroke(1, [[10, 10], [20, 10]])])
    root = ET.fromstring(plan_to_svg(plan))
    assert not list(root.iter(f"{SVG}image"))
    assert root.get("width") == "30" and root.get("height") == "20"


def _moves(code: str) -> list[dict[str, float]]:
    out = []
    for line in code.splitlines():
        line = line.split(";")[0].strip()
        if not line.startswith(("G0", "G1")):
            continue
        words = dict((m[0], float(m[1:])) for m in line.split()[1:])
        words["G"] = float(line.split()[0][1:])
        out.append(words)
    return out


def test_gcode_draws_every_stroke_with_pen_up_travel_and_flipped_y(tee) -> None:
    _, plan = tee
    cfg = GcodeConfig(pen_up_z_mm=4.0, pen_down_z_mm=-0.5, draw_feed_mm_min=1200.0)
    code = plan_to_gcode(plan, cfg)
    assert code.startswith(";") and "G21" in code and "G90" in code and code.rstrip().endswith("M2 ; end")
    moves = _moves(code)
    plunges = [m for m in moves if set(m) == {"G", "Z", "F"} and m["Z"] == -0.5]
    assert len(plunges) == len(plan.strokes)
    lifts = [m for m in moves if set(m) == {"G", "Z"} and m["Z"] == 4.0]
    assert len(lifts) == len(plan.strokes) + 1
    assert {m["F"] for m in moves if "F" in m and "X" in m and "Z" in m} == {1200.0}
    # first travel move goes to the first stroke's start in mm with Y up
    travel = next(m for m in moves if "X" in m and "Z" not in m)
    x, y = plan.strokes[0].start
    assert travel["X"] == pytest.approx(x / plan.px_per_mm, abs=1e-3)
    assert travel["Y"] == pytest.approx((160 - y) / plan.px_per_mm, abs=1e-3)
    assert all(m.get("A", 0) == 0 and m.get("B", 0) == 0 for m in moves)
    xs = [m["X"] for m in moves if "X" in m]
    assert min(xs) >= 0 and max(xs) <= 160 / plan.px_per_mm


def test_gcode_carries_depth_angles_and_elongation() -> None:
    pts = np.array([[0, 0], [10, 0], [20, 0]], float)
    s = Stroke(0, pts, z_mm=[-0.3, -0.6, -0.9], rotation_deg=[0, 15, 30], pitch_deg=[5, 5, 5],
               start_tangent=[-1, 0], end_tangent=[1, 0])
    plan = DrawingPlan((10, 40), 1.0, [s], z_offset_mm=-0.1)
    plan.elongate(0, "end", 4.0)
    moves = _moves(plan_to_gcode(plan, GcodeConfig(flip_y=False)))
    draw = [m for m in moves if "X" in m and "Z" in m]
    assert [round(m["Z"], 3) for m in draw] == [-0.7, -1.0, -1.0]
    assert [m["A"] for m in draw] == [15.0, 30.0, 30.0] and all(m["B"] == 5.0 for m in draw)
    assert draw[-1]["X"] == pytest.approx(24.0)


def test_gcode_refuses_bad_settings_and_oversized_drawings(tee) -> None:
    _, plan = tee
    with pytest.raises(ConfigError, match="pen_up_z_mm"):
        plan_to_gcode(plan, GcodeConfig(pen_up_z_mm=0.0, pen_down_z_mm=0.0))
    big = DrawingPlan((5000, 5000), 1.0, [Stroke(0, [[0, 0], [1, 1]])])
    with pytest.raises(ConfigError, match="working area"):
        plan_to_gcode(big)


def test_simplification_keeps_corners() -> None:
    pts = np.vstack([np.stack([np.arange(0, 50.0), np.zeros(50)], 1),
                     np.stack([np.full(50, 49.0), np.arange(1, 51.0)], 1)])
    plan = DrawingPlan((60, 60), 1.0, [Stroke(0, pts)])
    draw = [m for m in _moves(plan_to_gcode(plan, GcodeConfig(flip_y=False))) if "Z" in m and "X" in m]
    assert len(draw) == 2  # the corner and the far end; the start is the travel move
    assert draw[0]["X"] == pytest.approx(49.0) and draw[0]["Y"] == pytest.approx(0.0)


def test_bundled_planner_yaml_matches_the_code_defaults() -> None:
    cfg = load_config(PlannerConfig, default_config_path())
    assert _close(to_dict(cfg), to_dict(PlannerConfig()))
    with pytest.raises(ConfigError, match="theta_thre"):
        from_dict(PlannerConfig, {"extract": {"theta_thre": 10}})
    with pytest.raises(ConfigError, match=r"extract.theta_thre_deg: expected a value in \[0.0, 180.0\]"):
        from_dict(PlannerConfig, {"extract": {"theta_thre_deg": 400}})


def _close(a: dict, b: dict) -> bool:
    for k, v in a.items():
        if isinstance(v, dict):
            if not _close(v, b[k]):
                return False
        elif isinstance(v, float):
            if abs(v - b[k]) > 1e-6 * max(1.0, abs(v)):
                return False
        elif v != b[k]:
            return False
    return set(a) == set(b)


def test_gcode_numbers_are_plain() -> None:
    plan = DrawingPlan((10, 10), 1.0, [Stroke(0, [[1, 1], [2, 2]])])
    code = plan_to_gcode(plan)
    assert not re.search(r"-0\.000|e[+-]\d", code)
