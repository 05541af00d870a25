"""The learned corners (``ExtractConfig(corners="learned")``): they recover strokes the corner
rules lose, keep the writing conventions the rules encode (a box closed past its side, a turn
inside one stroke, a tick on a curve, a brush's shoulder), label their fit's bends from the
truth as the docstring says, and refuse a bad model file by name."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from planners.extract import ExtractConfig, corner_samples, extract_plan, load_corner_model
from planners.extract_corners import CORNER_FEATURES
from planners.ground_truth import (
    SyntheticDrawing,
    densify,
    kanji_drawing,
    render,
    strokes_recovered,
)
from planners.types import Drawing
from robodraw_core.errors import ConfigError

LEARNED = ExtractConfig(corners="learned")
L, R, T, B = 60.0, 180.0, 50.0, 190.0
ROOT = Path(__file__).resolve().parents[1]


def _plan(strokes: list[np.ndarray], width: float, config: ExtractConfig = LEARNED):
    return extract_plan(Drawing(ink=render([densify(s) for s in strokes], (240, 240), width)
                                < 128), config)


def _junctions(plan) -> np.ndarray:
    return np.array([j.xy for j in plan.junctions if j.kind == "junction"]).reshape(-1, 2)


def _assert_whole_with_junctions(strokes: list[np.ndarray], width: float,
                                 corners: tuple[tuple[float, float], ...]) -> None:
    """One extracted stroke per written one, each whole, and a junction at each corner only."""
    plan = _plan(strokes, width)
    assert len(plan.strokes) == len(strokes)
    assert strokes_recovered([densify(s) for s in strokes], [s.points for s in plan.strokes],
                             width).all()
    j = _junctions(plan)
    assert len(j) == len(corners) and all(np.linalg.norm(j - c, axis=1).min() < 1.5 * width
                                          for c in corners)


def _fit_corners():
    spec = importlib.util.spec_from_file_location("fit_corners",
                                                  ROOT / "benchmarks" / "fit_corners.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("char", ["去", "成", "必"])
def test_learned_corners_recover_strokes_the_corner_rules_lose(char: str) -> None:
    sd = kanji_drawing(char, 580, 8.0)
    d = sd.drawing()
    rules = [s.points for s in extract_plan(d, ExtractConfig(corners="rules")).strokes]
    learned = [s.points for s in extract_plan(d, LEARNED).strokes]
    assert strokes_recovered(sd.strokes, learned, sd.width).all()
    assert strokes_recovered(sd.strokes, rules, sd.width).sum() <= len(sd.strokes) - 1


@pytest.mark.parametrize("width", [5.0, 8.0, 12.0])
def test_a_box_closed_past_its_right_side_is_still_four_strokes_with_two_junctions(
        width: float) -> None:
    o = 1.2 * width
    box = [np.array([[L, T], [L, B]]), np.array([[L, T], [R + o, T]]),
           np.array([[R, T], [R, B]]), np.array([[L, B], [R + o, B]])]
    _assert_whole_with_junctions(box, width, ((R, T), (R, B)))


@pytest.mark.parametrize("shape", ["heng_zhe", "shu_ti", "heng_pie", "pie_zhe"])
@pytest.mark.parametrize("width", [5.0, 9.0])
def test_a_turn_inside_one_written_stroke_is_still_one_stroke(shape: str, width: float) -> None:
    stroke = np.array({
        "heng_zhe": [[L, T], [R, T], [R, B]],
        "shu_ti": [[L, T], [L, B], [L + 60.0, B - 35.0]],
        "heng_pie": [[L, T], [R, T], [L + 20.0, B]],
        "pie_zhe": [[130.0, 40.0], [70.0, 170.0], [190.0, 160.0]],
    }[shape])
    plan = _plan([stroke], width)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0


def test_a_tick_on_a_curve_and_a_brush_shoulder_are_still_no_strokes() -> None:
    w = 8.0
    t = np.linspace(np.pi * 0.15, np.pi * 0.85, 120)
    arc = np.stack([120 + 90 * np.cos(t), 200 - 90 * np.sin(t)], axis=1)
    plan = _plan([arc, np.array([arc[60], arc[60] + [0.0, -w]])], w)
    assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0
    # a 横折 pressed into a shoulder that bulges past the corner: the rules' veto stands
    for width in (5.0, 8.0, 10.0):
        gray = render([densify(np.array([[L, T], [R, T], [R, B]]))], (240, 240), width)
        cv2.circle(gray, (int(round(R + 1.2 * width)), int(T)), int(round(1.1 * width)), 0, -1)
        plan = extract_plan(Drawing(ink=gray < 128), LEARNED)
        assert len(plan.strokes) == 1 and len(_junctions(plan)) == 0


def test_the_fit_labels_a_turn_one_stroke_and_an_l_of_two_strokes_two() -> None:
    fit = _fit_corners()
    w = 8.0
    turn = [np.array([[L, T], [R, T], [R, B]])]
    ell = [np.array([[L, T], [R, T]]), np.array([[R, T], [R, B]])]
    for strokes, want in ((turn, 0), (ell, 1)):
        dens = [densify(s) for s in strokes]
        sd = SyntheticDrawing(render(dens, (240, 240), w), dens, np.zeros((0, 2)), w)
        samples = corner_samples(sd.drawing())
        assert len(samples) == 1 and samples[0].features.shape == (len(CORNER_FEATURES),)
        assert fit.corner_label(sd, samples[0]) == want
        assert fit.junction_label(sd, samples[0]) == 0.0  # no true junction at the corner


def test_the_shipped_model_records_its_fit_and_a_bad_file_is_named(tmp_path: Path) -> None:
    m = load_corner_model()
    meta = m.meta or {}
    assert meta["split"] == "tune" and meta["command"].startswith("python benchmarks/fit_corners.py")
    assert meta["cv_accuracy"] > meta["cv_rule_accuracy"]
    bad = {**m.to_json(), "features": list(CORNER_FEATURES[:-1])}
    p = tmp_path / "corners.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(ConfigError, match=r"corners.json: features: expected"):
        extract_plan(Drawing(ink=render([np.array([[20.0, 20.0], [100.0, 20.0]])], (64, 128),
                                        5.0) < 128), ExtractConfig(corners="learned",
                                                                   corner_model=str(p)))
    with pytest.raises(ConfigError, match=r"nothing.json: no model file .*fit_corners"):
        load_corner_model(str(tmp_path / "nothing.json"))


@pytest.mark.parametrize("shape", ["top_left", "bottom_right", "roof"])
def test_an_l_where_two_written_strokes_meet_is_still_two_strokes(shape: str) -> None:
    w = 8.0
    strokes = {"top_left": [np.array([[L, T], [L, B]]), np.array([[L, T], [R, T]])],
               "bottom_right": [np.array([[R, T], [R, B]]), np.array([[L, B], [R, B]])],
               "roof": [np.array([[120.0, 40.0], [50.0, 200.0]]),
                        np.array([[120.0, 40.0], [190.0, 200.0]])]}[shape]
    plan = _plan(strokes, w)
    assert len(plan.strokes) == 2 and len(_junctions(plan)) == 0
    assert strokes_recovered([densify(s) for s in strokes], [s.points for s in plan.strokes],
                             w).all()


@pytest.mark.parametrize("width", [5.0, 8.0, 10.0])
def test_a_box_written_with_a_heng_zhe_is_still_three_strokes(width: float) -> None:
    o = 1.2 * width
    box = [np.array([[L, T], [L, B + o]]), np.array([[L, T], [R, T], [R, B]]),
           np.array([[L, B], [R + o, B]])]
    _assert_whole_with_junctions(box, width, ((L, B), (R, B)))
