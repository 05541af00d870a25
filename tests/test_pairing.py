"""The learned junction pairing: its features, its greedy choice, its model file, and that it
recovers strokes the thesis's angle rule loses."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from planners.extract import ExtractConfig, extract_plan, pairing_samples
from planners.ground_truth import kanji_drawing, render, strokes_recovered
from planners.pairing import (
    FEATURES,
    EndGeometry,
    PairingModel,
    greedy_pairs,
    load_model,
    pair_features,
)
from planners.reconnect import cross_angle_matrix
from planners.types import Drawing
from robodraw_core.errors import ConfigError


def _end(t: tuple[float, float], length: float = 10.0, free: bool = True) -> EndGeometry:
    v = np.asarray(t, float) / np.linalg.norm(t)
    return EndGeometry(v, np.zeros(2), length, free, 1.0)


def test_features_tell_a_straight_continuation_from_a_stem() -> None:
    # a T: the bar's two halves point into the junction from left and right, the stem from below
    ends = [_end((1, 0)), _end((-1, 0)), _end((0, -1))]
    ang = cross_angle_matrix(np.stack([e.tangent for e in ends]))
    fb = pair_features(ends, ang, 0, 1, {(0, 1)})
    bar = dict(zip(FEATURES, fb))
    st = dict(zip(FEATURES, pair_features(ends, ang, 0, 2, {(0, 1)})))
    assert len(fb) == len(FEATURES)
    assert bar["angle"] == pytest.approx(0.0, abs=1e-9) and st["angle"] == pytest.approx(0.5)
    assert bar["mutual_best"] == 1.0 and st["mutual_best"] == 0.0
    assert bar["rule_pair"] == 1.0 and st["rule_pair"] == 0.0
    assert bar["horizontal"] == pytest.approx(1.0) and bar["arms3"] == 1.0
    # the third arm of the bar's pair is the stem, square to the line
    assert bar["third_x"] == pytest.approx(0.0, abs=1e-9) and abs(bar["third_y"]) == pytest.approx(1.0)
    assert bar["third_dev"] == pytest.approx(0.5)


def test_greedy_pairs_take_each_end_once_and_stop_at_the_threshold() -> None:
    pairs = [(0, 1), (0, 2), (1, 2), (2, 3)]
    prob = np.array([0.9, 0.95, 0.2, 0.6])
    assert greedy_pairs(prob, pairs, 0.5) == [(0, 2)]  # (2, 3) would reuse end 2
    assert greedy_pairs(np.array([0.9, 0.1, 0.1, 0.7]), pairs, 0.5) == [(0, 1), (2, 3)]
    assert greedy_pairs(np.array([0.9, 0.1, 0.1, 0.7]), pairs, 0.8) == [(0, 1)]


def test_model_file_errors_name_the_file_and_field(tmp_path) -> None:
    good = load_model().to_json()
    cases = {
        "features": ({**good, "features": good["features"][:-1]}, "features: expected"),
        "w1": ({**good, "w1": good["w1"][:-1]}, "w1: expected shape"),
        "threshold": ({**good, "threshold": 1.5}, "threshold: expected in (0, 1)"),
        "missing": ({k: v for k, v in good.items() if k != "b2"}, "missing key 'b2'"),
    }
    for name, (d, msg) in cases.items():
        p = tmp_path / f"{name}.json"
        p.write_text(json.dumps(d))
        with pytest.raises(ConfigError, match=re.escape(msg)) as e:
            load_model(str(p))
        assert str(p) in str(e.value)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="not JSON"):
        load_model(str(bad))
    for name, text, msg in (("list", "[1, 2]", "expected a JSON object, got list"),
                            ("words", json.dumps({**good, "b1": ["a"] * len(good["b1"])}),
                             "expected numbers")):
        p = tmp_path / f"{name}.json"
        p.write_text(text)
        with pytest.raises(ConfigError, match=msg):
            load_model(str(p))
    with pytest.raises(ConfigError, match="cannot read"):
        load_model(str(tmp_path))  # a directory
    m = PairingModel.from_json(good)
    x = np.zeros((3, len(FEATURES)))
    assert np.allclose(m.prob(x), load_model().prob(x))


def test_shipped_model_records_its_fit() -> None:
    meta = load_model().meta or {}
    assert meta["split"] == "tune" and meta["command"].startswith("python benchmarks/fit_pairing.py")
    assert meta["cv_pair_accuracy"] > meta["cv_rule_pair_accuracy"]


@pytest.mark.parametrize("char", ["越", "集"])
def test_learned_pairing_recovers_strokes_the_angle_rule_loses(char: str) -> None:
    sd = kanji_drawing(char, 580, 8.0)
    d = sd.drawing()
    rules = [s.points for s in extract_plan(d, ExtractConfig(pairing="rules")).strokes]
    learned = [s.points for s in extract_plan(d, ExtractConfig(pairing="learned")).strokes]
    assert strokes_recovered(sd.strokes, learned, sd.width).all()
    assert strokes_recovered(sd.strokes, rules, sd.width).sum() <= len(sd.strokes) - 1


def test_learned_pairing_keeps_a_cross_and_a_t() -> None:
    # a cross is two strokes through one junction; a T is a bar and a stem ending on it
    w = 8.0
    cross = [np.array([[60.0, 150.0], [240.0, 150.0]]), np.array([[150.0, 60.0], [150.0, 240.0]])]
    tee = [np.array([[60.0, 80.0], [240.0, 80.0]]), np.array([[150.0, 80.0], [150.0, 240.0]])]
    for strokes in (cross, tee):
        gray = render(strokes, (300, 300), w)
        plan = extract_plan(Drawing(ink=gray < 128, px_per_mm=1 / 0.3, gray=gray))
        assert len(plan.strokes) == 2
        assert sum(j.kind == "junction" for j in plan.junctions) == 1


def test_pairing_samples_list_every_candidate_pair_below_the_gate() -> None:
    samples = pairing_samples(kanji_drawing("十", 580, 8.0).drawing())
    assert len(samples) == 1
    s = samples[0]
    assert len(s.ends_xy) == 4 and s.features.shape == (len(s.pairs), len(FEATURES))
    angle = s.features[:, FEATURES.index("angle")] * 180
    assert (angle < ExtractConfig().pairing_max_deg).all()
    assert len(s.rule) == 2 and set(s.rule) <= set(s.pairs)  # the two straight continuations
    assert angle[[s.pairs.index(p) for p in s.rule]].max() < 20


def test_learned_pairing_never_joins_an_arrow_heads_barbs() -> None:
    shaft = np.array([[20, 100], [170, 100]], float)
    barbs = [np.array([[170, 100], [130, 75]], float), np.array([[170, 100], [130, 125]], float)]
    d = Drawing(ink=render([shaft, *barbs], (200, 200), 6.0) < 128)
    plan = extract_plan(d, ExtractConfig(pairing="learned"))
    assert len(plan.strokes) == 3
    assert strokes_recovered([shaft, *barbs], [s.points for s in plan.strokes], 6.0).all()
