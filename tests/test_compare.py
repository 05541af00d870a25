"""robodraw compare: same seeds → same JSON, CIs that hold their estimates, one-line errors, Ray."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agents.evaluation.compare import (
    FORMAT,
    PolicySpec,
    WorkerCache,
    parse_policies,
    strip_timing,
    with_env_variants,
)
from agents.evaluation.stats import SUMMARY_FIGURES, bootstrap_ci, summarize, wilson_ci
from agents.reports.compare_page import load_compare
from robodraw.cli import main
from robodraw_env.corpus import SyntheticSpec, synthetic_drawing

ENV = "robodraw/DrawTrain-v0"


@pytest.fixture(scope="module")
def drawing_dir(tmp_path_factory) -> Path:
    """Three small generated drawings as PNG files (the DrawTrain canvas is 192 px)."""
    import cv2

    d = tmp_path_factory.mktemp("drawings")
    for k, name in enumerate(("alpha", "beta", "gamma")):
        dr = synthetic_drawing(np.random.default_rng(10 + k), SyntheticSpec(size=192, min_strokes=4, max_strokes=6))
        cv2.imwrite(str(d / f"{name}.png"), np.where(dr.ink, 0, 255).astype(np.uint8))
    return d


def _compare(capsys, out: Path, *extra: str) -> dict:
    assert main(["compare", "--env-id", ENV, "--out", str(out), "--json", *extra]) == 0
    doc = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert json.loads((out / "compare.json").read_text()) == doc  # the file is what was printed
    return doc


def test_compare_on_three_drawings_is_reproducible_and_renders(tmp_path, capsys, drawing_dir):
    args = ("--drawings", str(drawing_dir), "--episodes", "3", "--seed", "7")
    record = tmp_path / "figures" / "cmp.json"
    a = _compare(capsys, tmp_path / "a", *args, "--record", str(record), "--paired", "rule",
                 "--what", "two correctors on three drawings")
    b = _compare(capsys, tmp_path / "b", *args)
    # the record the README would quote: summaries with CIs, what each statistic is, provenance
    rec = json.loads(record.read_text())
    assert rec["episodes"] == 3 and rec["seed"] == 7 and rec["what"].startswith("two correctors")
    assert [s["name"] for s in rec["summaries"]] == ["rule", "proportional"]
    assert rec["summaries"][0]["success_rate"] == a["policies"][0]["summary"]["success_rate"]
    assert "Wilson" in rec["statistics"]["success_rate"]
    assert rec["run"]["command"].startswith("robodraw compare") and rec["run"]["commit"]
    (diff,) = rec["against"]
    assert diff["other"] == "proportional" and diff["differences"]["mean_iterations"]["episodes"] == 3
    assert a["format"] == FORMAT
    assert a["run"]["wall_s"] > 0 and "wall_s" in a["policies"][0]["episodes"][0]
    assert strip_timing(a) == strip_timing(b)
    for p in a["policies"]:  # same pictures, byte for byte
        for e in p["episodes"]:
            assert (tmp_path / "a" / e["final_image"]).read_bytes() == (tmp_path / "b" / e["final_image"]).read_bytes()
    assert [p["name"] for p in a["policies"]] == ["rule", "proportional"]
    # every policy played the same seeds on the same drawings, each drawing once
    plays = [[(e["seed"], e["drawing"]) for e in p["episodes"]] for p in a["policies"]]
    assert plays[0] == plays[1] == [(7, "alpha"), (8, "beta"), (9, "gamma")]
    for p in a["policies"]:
        s, eps = p["summary"], p["episodes"]
        assert s["success_rate"]["value"] == pytest.approx(np.mean([e["success"] for e in eps]))
        assert s["mean_final_f1"]["value"] == pytest.approx(np.mean([e["final_f1"] for e in eps]))
        for name, f in s.items():
            if f["ci"] is not None:
                assert f["ci_low"] - 1e-12 <= f["value"] <= f["ci_high"] + 1e-12, (p["name"], name)
        for e in eps:
            last = e["per_iteration"][-1]
            assert len(e["per_iteration"]) == e["iterations"]
            assert last["f1"] == e["final_f1"] and last["ink_outside"] == e["ink_outside"]
            assert e["junction_fraction"] == (e["junctions_connected"] / e["junctions_total"]
                                              if e["junctions_total"] else 1.0)
            assert e["executions_to_acceptance"] == (e["iterations"] if e["success"] else None)
            assert (e["reason"] == "accepted") == e["success"]
            import cv2

            img = cv2.imread(str(tmp_path / "a" / e["final_image"]))
            assert img.shape == (192, 192, 3)  # the full-resolution overlap picture
    # the proportional corrector reacts to what it measured: its episodes are not the rule's
    assert [e["iterations"] for e in a["policies"][0]["episodes"]] != \
           [e["iterations"] for e in a["policies"][1]["episodes"]]
    # another seed draws other brushes: the comparison is not a constant
    c = _compare(capsys, tmp_path / "c", "--drawings", str(drawing_dir), "--episodes", "3", "--seed", "8")
    assert strip_timing(c)["policies"] != strip_timing(a)["policies"]
    assert (tmp_path / "a" / "compare.png").stat().st_size > 10_000
    # robodraw report renders it: a table with the CIs given, a picture per episode
    assert main(["report", str(tmp_path / "a" / "compare.json"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rep["kind"] == "compare" and rep["policies"] == 2
    html = (tmp_path / "a" / "compare.html").read_text()
    assert "no image recorded" not in html and html.count("data:image/png;base64") >= 6
    f = load_compare(tmp_path / "a" / "compare.json")[0].summary["success_rate"]
    assert not f.computed and list(f.ci) == a["policies"][0]["summary"]["success_rate"]["ci"]


def test_text_table_has_every_policy_with_intervals(tmp_path, capsys):
    assert main(["compare", "--env-id", ENV, "--episodes", "2", "--out", str(tmp_path), "--policies",
                 "rule,p=proportional", "--drawings", "synthetic", "--seed", "4"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:3] == ["policy", "episodes", "success"]
    assert out[1].startswith("rule ") and out[2].startswith("p ")
    assert "[" in out[1] and "95 % CI" in out[3]
    doc = json.loads((tmp_path / "compare.json").read_text())
    # a corpus spec goes to the env; a generated drawing is named by its id, the same for
    # every policy
    assert doc["env_kwargs"] == {"corpus": "synthetic"}
    names = [[e["drawing"] for e in p["episodes"]] for p in doc["policies"]]
    assert names[0] == names[1] and all(n.startswith("synthetic:") for n in names[1])
    assert len(set(names[1])) == 2


def test_several_env_kwargs_run_every_policy_under_each(tmp_path, capsys):
    """Two budgets, same seeds: the longer episodes start exactly as the shorter ones."""
    doc = _compare(capsys, tmp_path, "--episodes", "2", "--env-kwargs", '{"max_iterations": 2}',
                   "--env-kwargs", '{"max_iterations": 4}')
    assert [p["name"] for p in doc["policies"]] == [
        "rule [max_iterations=2]", "proportional [max_iterations=2]",
        "rule [max_iterations=4]", "proportional [max_iterations=4]"]
    assert doc["env_kwargs"] == [{"max_iterations": 2}, {"max_iterations": 4}]
    short, long = doc["policies"][0], doc["policies"][2]
    assert short["env_kwargs"] == {"max_iterations": 2}
    for a, b in zip(short["episodes"], long["episodes"]):
        assert a["seed"] == b["seed"] and a["iterations"] <= 2 and b["iterations"] <= 4
        assert b["per_iteration"][:a["iterations"]] == a["per_iteration"]
    rule = [PolicySpec("rule", "rule")]
    named = with_env_variants(rule, [{"max_iterations": 4}, {"max_iterations": 4, "z_start": "calibrated"}])
    assert [p.name for p in named] == ["rule [z_start=default]", "rule [z_start=calibrated]"]
    assert named[1].env_kwargs == {"max_iterations": 4, "z_start": "calibrated"}
    assert [p.name for p in with_env_variants(rule, [{}, {}])] == ["rule [#1]", "rule [#2]"]
    assert with_env_variants(rule, [{"a": 1}])[0].name == "rule"  # one set: names as given
    images = {e["final_image"] for p in doc["policies"] for e in p["episodes"]}
    assert len(images) == 8  # one picture per (entry, seed), none overwritten


def _rows(seed: int = 0, n: int = 12) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        ok = bool(rng.random() < 0.7)
        it = int(rng.integers(2, 10)) if ok else 10
        rows.append({"terminated": ok, "success": ok, "iterations": it, "reason": "accepted" if ok else "iteration budget",
                     "final_iou": float(rng.uniform(0.4, 0.8)), "final_f1": float(rng.uniform(0.5, 0.9)),
                     "junction_fraction": float(rng.uniform(0.5, 1)), "end_fraction": 1.0,
                     "ink_outside": float(rng.uniform(0, 0.3)), "return": float(rng.normal()),
                     "final_f1_tolerant": float(rng.uniform(0.8, 1.0)), "faithful": ok,
                     "width_error": float(rng.uniform(0, 0.3)),
                     "centreline_mean_mm": float(rng.uniform(0, 0.5)),
                     "centreline_p95_mm": float(rng.uniform(0.2, 2.0)),
                     "end_reached_fraction": float(rng.uniform(0.5, 1)),
                     "end_over_mm": float(rng.uniform(0, 3)), "per_iteration": []})
    return rows


def test_summary_cis_contain_the_estimate_and_are_seeded():
    rows = _rows()
    s = summarize(rows, "x")
    assert s == summarize(rows, "x")  # seeded: the same records, the same intervals
    assert set(s["ci"]) == set(SUMMARY_FIGURES)
    for name in SUMMARY_FIGURES:
        lo, hi = s["ci"][name]
        assert lo <= s[name] <= hi, name
    assert s["ci"]["mean_final_iou"][0] < s["ci"]["mean_final_iou"][1]  # a real spread, not a point
    other = summarize(rows, "x", ci_seed=1)
    assert other["ci"]["mean_final_iou"] != s["ci"]["mean_final_iou"]
    assert other["mean_final_iou"] == s["mean_final_iou"]
    k = sum(r["success"] for r in rows)
    assert s["success_rate"] == k / len(rows) and s["ci"]["success_rate"] == list(wilson_ci(k, len(rows)))
    ok_its = [r["iterations"] for r in rows if r["success"]]
    assert s["median_iterations"] == float(np.median(ok_its))  # over accepted episodes only
    assert s["reasons"] == {"accepted": k, "iteration budget": len(rows) - k}
    # the same percentile bootstrap as the report's own (an independent, per-row implementation)
    assert s["ci"]["mean_final_iou"] == pytest.approx(list(bootstrap_ci(rows, "final_iou:mean")))
    assert s["ci"]["median_iterations"] == pytest.approx(list(bootstrap_ci(rows, "iterations:median_ok")))
    # kept keys: what callers of evaluate read before
    for key in ("policy", "episodes", "success_rate", "median_iterations", "median_iterations_all",
                "mean_final_iou", "mean_final_f1", "per_episode"):
        assert key in s
    one = summarize(rows[:1])
    assert one["ci"]["mean_final_iou"] is None and one["mean_final_iou"] == rows[0]["final_iou"]
    none_ok = summarize([{**r, "success": False, "terminated": False} for r in rows])
    assert none_ok["median_iterations"] is None and none_ok["ci"]["median_iterations"] is None
    assert none_ok["ci"]["success_rate"][0] == 0.0 < none_ok["ci"]["success_rate"][1]


@pytest.mark.parametrize("extra, needle", [
    (["--env-kwargs", "{z_start: calibrated"], "--env-kwargs: malformed JSON"),
    (["--env-kwargs", "[1, 2]"], "--env-kwargs: expected a JSON object, got list"),
    (["--env-kwargs", '{"no_such_option": 1}'], "no_such_option"),
    (["--policies", "rule,greedy"], "--policies: unknown policy 'greedy'"),
    (["--policies", "rule,,proportional"], "--policies: expected a comma-separated list"),
    (["--policies", "missing/model.zip"], "policy file not found"),
    (["--episodes", "0"], "--episodes: expected >= 1"),
    (["--drawings", "no-such-corpus"], "no-such-corpus"),
    (["--record", "r.json", "--paired", "ilc"], "--paired: expected one of --policies' names"),
    (["--paired", "rule"], "--paired goes with --record FILE"),
])
def test_bad_options_are_one_line_errors(tmp_path, capsys, extra, needle):
    assert main(["compare", "--env-id", ENV, "--episodes", "1", "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    err = [x for x in err if not x.startswith("compare:")]  # no progress bar started
    assert len(err) == 1 and err[0].startswith("robodraw compare: error: ") and needle in err[0], err
    assert not (tmp_path / "o" / "compare.json").exists()


def test_policy_names():
    specs = parse_policies("rule, proportional,fast=rule,rule")
    assert [(s.name, s.source) for s in specs] == [("rule", "rule"), ("proportional", "proportional"),
                                                   ("fast", "rule"), ("rule-2", "rule")]


def test_a_shipped_model_loads_where_its_path_does_not_exist(tmp_path):
    """A cluster worker gets the model's bytes with its task, not a path on the driver's disk."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym
    from stable_baselines3 import PPO

    import robodraw_env  # noqa: F401

    env = gym.make(ENV)
    path = tmp_path / "run" / "model.zip"
    path.parent.mkdir()
    PPO("MultiInputPolicy", env, n_steps=16, batch_size=16, seed=0).save(path)
    spec = parse_policies(f"ppo={path}")[0].shipped()
    assert spec.blobs and spec.blobs[0][0] == "model.zip"
    moved = PolicySpec(spec.name, str(tmp_path / "elsewhere" / "model.zip"), spec.blobs)
    cache = WorkerCache()
    try:
        pol = cache.policy(moved, "k", env)
        obs, _ = env.reset(seed=0)
        from agents.policy import make_policy

        want = make_policy(str(path), env).predict(obs)
        assert np.array_equal(pol.predict(obs), want)
    finally:
        cache.close()
        env.close()
    assert parse_policies(str(path))[0].name == "run"  # a generic stem is named by its folder


@pytest.fixture(scope="module")
def ray_cluster():
    """A 2-worker local Ray cluster, shared by the Ray tests (starting one takes seconds)."""
    ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'robodraw[cluster]'")
    from agents.evaluation.fanout import init_ray

    _, started = init_ray(None, num_cpus=2)
    assert ray.cluster_resources().get("CPU") == 2
    yield ray
    if started:
        ray.shutdown()


def test_ray_fanout_matches_the_in_process_run(tmp_path, capsys, ray_cluster):
    args = ("--episodes", "2", "--seed", "3", "--policies", "rule,proportional")
    local = _compare(capsys, tmp_path / "local", *args)
    fanned = _compare(capsys, tmp_path / "ray", *args, "--ray")
    assert fanned["run"]["runner"] == "ray" and local["run"]["runner"] == "in-process"
    assert strip_timing(fanned) == strip_timing(local)
    for p in local["policies"]:
        for e in p["episodes"]:
            assert (tmp_path / "local" / e["final_image"]).read_bytes() == \
                   (tmp_path / "ray" / e["final_image"]).read_bytes()
    # evaluate --ray: the same JSON as evaluate, byte for byte
    outs = []
    for extra in ([], ["--ray"]):
        assert main(["evaluate", "--env-id", ENV, "--episodes", "2", "--seed", "3", "--policy",
                     "proportional", "--json", *extra]) == 0
        outs.append(capsys.readouterr().out.strip().splitlines()[-1])
    assert outs[0] == outs[1]
    assert json.loads(outs[0])["ci"]["success_rate"] is not None


def test_compare_on_the_faithful_task_reports_the_per_stroke_figures_for_every_policy(tmp_path, capsys,
                                                                                   drawing_dir):
    kw = json.dumps({"rectification": "oracle", "render_camera": False})
    out = tmp_path / "f"
    assert main(["compare", "--env-id", "robodraw/DrawFaithful-v0", "--env-kwargs", kw,
                 "--policies", "ilc,rule", "--drawings", str(drawing_dir), "--episodes", "2",
                 "--max-iterations", "3", "--out", str(out)]) == 0
    table = capsys.readouterr().out
    for col in ("F1 0.3 mm", "ends reached", "overshoot mm", "width err", "centreline mm"):
        assert col in table
    doc = json.loads((out / "compare.json").read_text())
    for p in doc["policies"]:
        for e in p["episodes"]:
            for k in ("final_f1_tolerant", "end_reached_fraction", "end_over_mm", "width_error",
                      "centreline_mean_mm", "centreline_p95_mm", "faithful"):
                assert e[k] is not None, (p["name"], k)
            assert e["final_f1_tolerant"] >= e["final_f1"]
        assert p["summary"]["mean_width_error"]["value"] is not None
    assert main(["report", str(out / "compare.json")]) == 0
    html = (out / "compare.html").read_text()
    assert "free ends reached" in html and "centreline deviation" in html


def test_a_paired_difference_matches_episodes_by_seed_and_its_ci_says_when_it_is_real() -> None:
    from agents.evaluation.stats import paired_difference

    rng = np.random.default_rng(0)
    base = rng.uniform(0.7, 0.9, 40)  # what a seed's drawing allows: shared by both policies
    a = [{"seed": s, "success": True, "iterations": 2, "final_f1": float(f + 0.01)}
         for s, f in enumerate(base)]
    b = [{"seed": s, "success": s % 4 != 0, "iterations": 3, "final_f1": float(f)}
         for s, f in reversed(list(enumerate(base)))]  # another order: matched by seed
    d = paired_difference(a, b, "mean_final_f1")
    assert d["difference"] == pytest.approx(0.01) and d["excludes_zero"]  # tiny but paired
    assert d["ci"][1] - d["ci"][0] < 1e-9  # the drawings' spread cancels exactly
    s = paired_difference(a, b, "success_rate")
    assert s["difference"] == pytest.approx(0.25) and s["excludes_zero"] and s["episodes"] == 40
    same = paired_difference(a, a, "mean_iterations")
    assert same["difference"] == 0.0 and not same["excludes_zero"]
    assert paired_difference(a[:1], b, "success_rate") is None
