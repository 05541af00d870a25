"""The comparison report: a CI table, quality-vs-executions curves, a grid of final executions."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.evaluation.evaluate import evaluate
from agents.evaluation.stats import bootstrap_ci, quality_curve, wilson_ci
from agents.policy import make_policy
from agents.reports.compare_page import load_compare, write_compare_report
from agents.run_log.loop import run_logged
from robodraw.cli import main
from robodraw_core.errors import InputError
from robodraw_env.corpus import SyntheticSpec, synthetic_drawing
from tests.report_helpers import parse


def _env():
    return gym.make("robodraw/DrawTrain-v0", max_iterations=4)


@pytest.fixture(scope="module")
def compare_json(tmp_path_factory) -> Path:
    """Two policies on two drawings, in the documented schema, with run directories."""
    root = tmp_path_factory.mktemp("compare")
    drawings = [synthetic_drawing(np.random.default_rng(s), SyntheticSpec(size=192, min_strokes=3, max_strokes=5))
                for s in (11, 12)]
    pols = []
    for name in ("rule", "proportional"):
        eps = []
        for k, d in enumerate(drawings):
            env = _env()
            s = run_logged(env, make_policy(name, env), d, root / f"{name}-{k}", seed=k)
            eps.append({"drawing": f"d{k}", "seed": k, "iterations": s["iterations"], "terminated": s["terminated"],
                        "reason": s["reason"], "final_iou": s["final"]["iou"],
                        "junctions_connected": s["final"]["junctions_connected"],
                        "junctions_total": s["final"]["junctions_total"],
                        "per_iteration": [{"executions": r["index"], "iou": r["iou"], "f1": r["iou"]}
                                          for r in s["per_iteration"]],
                        "run_dir": f"{name}-{k}"})  # relative to the JSON
        pols.append({"name": name, "summary": {"success_rate": {"value": 0.5, "ci": [0.1, 0.9]}},
                     "episodes": eps})
    p = root / "compare.json"
    p.write_text(json.dumps({"format": "robodraw.compare/1", "policies": pols}))
    return p


def test_table_curves_and_grid(compare_json, tmp_path):
    out = write_compare_report(compare_json, tmp_path / "c.html")
    page = parse(out)
    html = out.read_text()
    pols = load_compare(compare_json)
    assert [p.name for p in pols] == ["rule", "proportional"]
    # the given CI is shown as given; the computed ones contain their value and are marked
    assert "0.50<span class=\"sub\"> [0.50" not in html and "0.50<span class=\"sub\"> [0.10, 0.90]</span>" in html
    for p in pols:
        f = p.summary["mean_final_iou"]
        assert f.value == pytest.approx(np.mean([e["final_iou"] for e in p.episodes]))
        assert f.computed and f.ci is not None and f.ci[0] <= f.value <= f.ci[1]
        assert f"{f.value:.3f}<span class=\"sub\"> [{f.ci[0]:.3f}, {f.ci[1]:.3f}]†" in html
    # the quality-vs-executions plot: one line per policy
    assert html.count('aria-label="IoU vs executions') == 1
    assert all(f"<title>{p.name} at 1: " in html for p in pols)
    # the grid: every (drawing, policy) cell shows that run's final overlap
    assert len(page.srcs) == 4 and all(s.startswith("data:image/png;base64,") for s in page.srcs)
    linked = parse(write_compare_report(compare_json, compare_json.parent / "l.html", embed=False))
    assert sorted(linked.srcs) == sorted(
        f"{p.name}-{k}/iter_{e['iterations']:02d}/overlap.png" for p in pols for k, e in enumerate(p.episodes))
    assert all((compare_json.parent / s).is_file() for s in linked.srcs)


def test_given_cis_in_either_spelling_are_shown_as_given(tmp_path):
    eps = [{"seed": k, "iterations": 3, "terminated": True, "final_iou": 0.5 + 0.1 * k} for k in range(3)]
    doc = {"policies": [{"name": "a", "episodes": eps,
                         "summary": {"mean_final_iou": {"mean": 0.6, "ci_low": 0.55, "ci_high": 0.65}}},
                        {"name": "b", "episodes": eps, "mean_final_iou": {"value": 0.61, "ci": [0.5, 0.7]}}]}
    (tmp_path / "c.json").write_text(json.dumps(doc))
    a, b = load_compare(tmp_path / "c.json")
    assert (a.summary["mean_final_iou"].value, a.summary["mean_final_iou"].ci) == (0.6, (0.55, 0.65))
    assert (b.summary["mean_final_iou"].value, b.summary["mean_final_iou"].ci) == (0.61, (0.5, 0.7))
    assert not a.summary["mean_final_iou"].computed and a.summary["success_rate"].computed


def test_quality_curve_carries_the_last_value_of_episodes_that_stopped():
    eps = [{"per_iteration": [{"iou": 0.2}, {"iou": 0.6}]},
           {"per_iteration": [{"iou": 0.4}, {"iou": 0.5}, {"iou": 0.7}]}]
    xs, mean, lo, hi = quality_curve(eps, "iou")
    assert xs == [1, 2, 3]
    assert mean == pytest.approx([0.3, 0.55, 0.65])
    assert all(a <= m <= b for a, m, b in zip(lo, mean, hi))
    assert quality_curve([{"seed": 1}], "iou") is None


def test_bootstrap_ci_is_seeded_and_sensible():
    rows = [{"terminated": t} for t in (1, 1, 0, 1, 0, 1, 1, 1)]
    a = bootstrap_ci(rows, "terminated:mean")
    assert a == bootstrap_ci(rows, "terminated:mean")
    assert 0.2 < a[0] < 0.75 < a[1] <= 1.0
    assert bootstrap_ci(rows[:1], "terminated:mean") is None  # one episode: no interval


def test_wilson_interval_for_success_rates():
    assert wilson_ci(0, 3)[0] == 0.0 and 0.5 < wilson_ci(0, 3)[1] < 0.6  # 0/3 is not "certainly 0"
    lo, hi = wilson_ci(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-3) and hi == pytest.approx(0.9433, abs=1e-3)  # textbook


def test_evaluate_output_is_accepted(tmp_path, capsys):
    env = _env()
    res = evaluate(env, make_policy("rule", env), 3, seed=0, policy_name="rule")
    p = tmp_path / "eval.json"
    p.write_text(json.dumps(res))
    assert main(["report", str(p), "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out == {"report": str(tmp_path / "eval.html"), "kind": "compare", "policies": 1}
    html = (tmp_path / "eval.html").read_text()
    parse(tmp_path / "eval.html")
    assert f"{res['mean_final_iou']:.3f}<span" in html
    k, n = sum(e["terminated"] for e in res["per_episode"]), len(res["per_episode"])
    lo, hi = wilson_ci(k, n)
    assert f"{k / n:.2f}<span class=\"sub\"> [{lo:.2f}, {hi:.2f}]†" in html
    assert html.count("no image recorded") == 3  # evaluate keeps no pictures: said, not invented
    assert "no per-execution records" in html
    # a list of evaluate outputs is several policies
    p.write_text(json.dumps([res, {**res, "policy": "again"}]))
    assert [x.name for x in load_compare(p)] == ["rule", "again"]


@pytest.mark.parametrize("doc, msg", [
    ({"policies": []}, "non-empty list"),
    ({"policies": [{"episodes": []}]}, "policies[0]: missing 'name'"),
    ({"policies": [{"name": "a"}]}, "missing 'episodes'"),
    ({"policies": [{"name": "a", "episodes": [{}], "summary": {"success_rate": {"value": 1, "ci": 3}}}]},
     "success_rate.ci: expected [low, high]"),
    ({"runs": 1}, "expected a compare JSON"),
])
def test_malformed_compare_json_is_named(tmp_path, doc, msg):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="bad.json") as e:
        load_compare(p)
    assert msg in str(e.value)
