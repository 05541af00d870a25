"""The learned residual on ILC: zero weights are ILC, every head stays inside its bound and acts
where it should, model files are checked, and a training run writes a loadable record."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.ilc import ILCPolicy
from agents.learned.residual import (
    HEADS,
    ILC_HEADS,
    ResidualILCPolicy,
    free_mask,
    n_weights,
    split_weights,
    to_json,
)
from agents.learned.residual_train import (
    RECORD_KEYS,
    ResidualTrainConfig,
    episode_cost,
    train_residual,
)
from agents.obs import node_col, stroke_col
from agents.policy import make_policy
from robodraw_core.errors import ConfigError, InputError


def _faithful(**kw: Any):
    return gym.make("robodraw/DrawFaithful-v0", canvas_px=192, j_max=24, s_max=20,
                    rectification="oracle", render_camera=False, **kw).unwrapped


def _theta(**heads: list[float]) -> np.ndarray:
    return np.concatenate([np.asarray(heads.get(name, [0.0] * len(f)), float)
                           for name, (f, _) in HEADS.items()])


@pytest.fixture(scope="module")
def faithful_obs():
    env = _faithful(split="val")
    obs, _ = env.reset(seed=7001)
    yield env, obs
    env.close()


def test_zero_weights_act_exactly_as_ilc_on_both_tasks(faithful_obs) -> None:
    env, obs = faithful_obs
    assert np.array_equal(ResidualILCPolicy.for_env(env).predict(obs),
                          ILCPolicy.for_env(env).predict(obs))
    thesis = gym.make("robodraw/DrawTrain-v0").unwrapped
    o, _ = thesis.reset(seed=3)
    assert np.array_equal(ResidualILCPolicy.for_env(thesis).predict(o),
                          ILCPolicy.for_env(thesis).predict(o))


def test_heads_stay_inside_their_bounds_whatever_the_weights(faithful_obs) -> None:
    env, obs = faithful_obs
    il = ILCPolicy.for_env(env)
    base = il.predict(obs)
    n = obs["nodes"].shape[0]
    for w in (1e3, -1e3):
        res = ResidualILCPolicy.for_env(env, np.full(n_weights(ILC_HEADS), w),
                                        heads=ILC_HEADS).residual(obs, base)
        assert abs(res[0]) * il.dz_max_mm <= HEADS["depth"][1] + 1e-9
        mm_per_px = float(stroke_col(obs, "mm_per_px")[0])
        # an end is the end of at most two slotted strokes: at most twice the bound
        assert np.all(np.abs(res[1:1 + n]) * il.dl_max_px * mm_per_px
                      <= 2 * HEADS["ends"][1] + 1e-6)
        # the lateral gain scales ILC's own update by at most e^±bound
        k = (obs["strokes"].shape[1] - 13) // 2
        du = base[1 + n:].reshape(-1, 1 + k)[:, 1:]
        dres = res[1 + n:].reshape(-1, 1 + k)[:, 1:]
        assert np.all(np.abs(dres) <= (np.exp(HEADS["lateral"][1]) - 1) * np.abs(du) + 1e-9)


def test_the_ends_head_moves_free_ends_only_and_the_depth_head_the_global_z(faithful_obs) -> None:
    env, obs = faithful_obs
    base = ILCPolicy.for_env(env).predict(obs)
    n = obs["nodes"].shape[0]
    pol = ResidualILCPolicy.for_env(env, _theta(ends=[1.0, 0.0, 0.0, 0.0]))
    res = pol.residual(obs, base)
    free = (node_col(obs, "kind") > 0.5) & (node_col(obs, "present") > 0.5)
    assert free.any() and np.all(res[1:1 + n][free] > 0)  # every free end elongated
    assert np.all(res[1:1 + n][~free] == 0)  # junctions and padded slots untouched
    assert res[0] == 0 and not res[1 + n:].any()
    deeper = ResidualILCPolicy.for_env(env, _theta(depth=[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    r2 = deeper.residual(obs, base)
    assert r2[0] < 0 and not r2[1:].any()  # presses deeper, nothing else


SLOT_MODEL = "agents/learned/models/slot_ppo.zip"


def test_the_dl_gain_head_scales_the_base_elongation_within_its_bound() -> None:
    env = gym.make("robodraw/Draw-v0", canvas_px=192, j_max=24, obs_size=64,
                   rectification="oracle", render_camera=False, split="val").unwrapped
    obs, _ = env.reset(seed=7003)
    n = obs["nodes"].shape[0]
    plain = ResidualILCPolicy.for_env(env, base=SLOT_MODEL, heads=("dl_gain",))
    base = np.asarray(plain.base.predict(obs), np.float64)
    # zero weights: the saved model's action, exactly
    assert np.array_equal(plain.predict(obs), plain.base.predict(obs))
    present = node_col(obs, "present") > 0.5
    assert present.any() and np.any(base[1:1 + n][present] != 0)
    for w, lo, hi in ((-1e3, np.exp(-1.0), np.exp(-1.0)), (1e3, np.exp(1.0), np.exp(1.0)),
                      (0.3, 1.0, np.exp(1.0))):
        pol = ResidualILCPolicy.for_env(env, np.r_[w, np.zeros(6)], base=SLOT_MODEL,
                                        heads=("dl_gain",))
        res = pol.residual(obs, base)
        scaled = base[1:1 + n] + res[1:1 + n]
        on = present & (base[1:1 + n] != 0)
        ratio = scaled[on] / base[1:1 + n][on]
        assert np.all(ratio >= lo - 1e-9) and np.all(ratio <= hi + 1e-9)  # a gain, bounded
        assert not res[1:1 + n][~present].any() and res[0] == 0  # padded slots, depth untouched
    env.close()


def test_the_dl_gain_shortens_free_ends_only_when_the_pen_goes_deeper() -> None:
    """``free_planned_dz_mm``: a positive weight cuts the base's Δl at free ends when the
    depth step about to be executed presses deeper (negative), and leaves junctions alone."""
    env = gym.make("robodraw/Draw-v0", canvas_px=192, j_max=24, obs_size=64,
                   rectification="oracle", render_camera=False, split="val").unwrapped
    obs, _ = env.reset(seed=7003)
    n = obs["nodes"].shape[0]
    names = HEADS["dl_gain"][0]
    w = np.zeros(len(names))
    w[names.index("free_planned_dz_mm")] = 0.3
    pol = ResidualILCPolicy.for_env(env, w, base=SLOT_MODEL, heads=("dl_gain",))
    present = node_col(obs, "present") > 0.5
    free = present & (node_col(obs, "kind") > 0.5)
    junction = present & ~free
    assert free.any() and junction.any()
    for dz in (-0.8, 0.0, 0.8):  # the base's depth step, in action units
        base = np.asarray(pol.base.predict(obs), np.float64)
        base[0] = dz
        res = pol.residual(obs, base)[1:1 + n]
        dl = base[1:1 + n]
        assert not res[junction].any()
        on = free & (dl != 0)
        assert on.any()
        ratio = (dl[on] + res[on]) / dl[on]
        if dz < 0:
            assert np.all(ratio < 1.0)  # deeper: shorter elongation at the ends
        elif dz == 0:
            assert np.allclose(ratio, 1.0)
        else:
            assert np.all(ratio > 1.0)
    env.close()


def test_the_depth_head_presses_deeper_only_where_a_junction_is_open_with_no_gap() -> None:
    """``stuck_open``: a junction that elongation cannot close (open, no gap at its ends, as
    a crossing) makes a negative weight press deeper; an open junction with a gap, or none
    open, leaves the base's depth step alone."""
    from agents.learned.residual import stuck_open
    from robodraw_env.observation import NODE_FEATURES

    env = gym.make("robodraw/Draw-v0", canvas_px=192, j_max=24, obs_size=64,
                   rectification="oracle", render_camera=False, split="val").unwrapped
    obs, _ = env.reset(seed=7003)
    names = HEADS["depth"][0]
    w = np.zeros(len(names))
    w[names.index("stuck_open")] = -1.0
    pol = ResidualILCPolicy.for_env(env, w, base=SLOT_MODEL, heads=("depth",))
    col = {f: i for i, f in enumerate(NODE_FEATURES)}
    nodes = obs["nodes"].copy()
    present = nodes[:, col["present"]] > 0.5
    junction = np.flatnonzero(present & (nodes[:, col["kind"]] < 0.5))
    assert junction.size
    nodes[present, col["ok"]] = 1.0
    base = np.zeros(1 + nodes.shape[0])
    closed = {**obs, "nodes": nodes.copy()}
    assert stuck_open(closed) == 0 and pol.residual(closed, base)[0] == 0
    nodes[junction[0], col["ok"]] = 0.0
    nodes[junction[0], col["gap"]] = 0.2  # open, with a gap: elongation's job
    gap = {**obs, "nodes": nodes.copy()}
    assert stuck_open(gap) == 0 and pol.residual(gap, base)[0] == 0
    nodes[junction[0], col["gap"]] = 0.0  # open, nothing to elongate across
    stuck = {**obs, "nodes": nodes.copy()}
    assert stuck_open(stuck) == 1 and pol.residual(stuck, base)[0] < 0  # deeper
    env.close()


def test_a_residual_on_the_slot_model_loads_from_its_file_and_acts_at_any_canvas(
        tmp_path: Path) -> None:
    p = tmp_path / "r.json"
    p.write_text(json.dumps(to_json(np.array([0.2, 0, 0, 0, 0, 0, 0, -0.5, 0, 0, 0, 0, 0]),
                                    {"command": "test"}, ("dl_gain", "depth"), SLOT_MODEL)))
    for kw in ({"canvas_px": 192, "j_max": 24, "obs_size": 64}, {}):
        env = gym.make("robodraw/Draw-v0", rectification="oracle", render_camera=False, **kw)
        pol = make_policy(str(p), env)
        assert isinstance(pol, ResidualILCPolicy) and pol.base_spec == SLOT_MODEL
        assert np.allclose(pol.weights["dl_gain"], [0.2, 0, 0, 0, 0, 0, 0])
        assert np.allclose(pol.weights["depth"], [-0.5, 0, 0, 0, 0, 0])
        assert not pol.weights["ends"].any()  # a head the file lacks does not act
        obs, _ = env.reset(seed=7004)
        assert pol.predict(obs).shape == env.action_space.shape
        env.close()
    data = json.loads(p.read_text())
    p.write_text(json.dumps(dict(data, base=str(tmp_path / "none.zip"))))
    with pytest.raises(InputError, match="not found"):
        make_policy(str(p), gym.make("robodraw/DrawTrain-v0"))


def test_a_fixed_point_residual_is_zero_on_the_target_and_old_files_still_load(
        tmp_path: Path, faithful_obs) -> None:
    env, _ = faithful_obs
    mask = free_mask(ILC_HEADS, True)
    theta = np.where(mask, 0.8, 0.0)  # every free weight large, the held ones zero
    pol = ResidualILCPolicy.for_env(env, theta, heads=ILC_HEADS)
    it = 0.7  # late in the episode, the drawing on its target: no gap, no error, no depth change
    assert pol._head("depth", np.array([1.0, 0.0, 0.0, it, 0.0, 0.0])) == 0
    assert pol._head("ends", np.array([1.0, 0.0, 0.0, 0.0])) == 0
    full = ResidualILCPolicy.for_env(env, np.full(n_weights(ILC_HEADS), 0.8), heads=ILC_HEADS)
    assert full._head("depth", np.array([1.0, 0.0, 0.0, it, 0.0, 0.0])) != 0  # what it prevents
    # a file of the first models: four depth features, no late_gap
    p = tmp_path / "old.json"
    p.write_text(json.dumps({"kind": "residual_ilc", "heads": {
        "depth": {"features": ["bias", "width_gap", "too_thin", "iteration"],
                  "weights": [0.1, -1.0, -0.3, -0.1]},
        "ends": {"features": list(HEADS["ends"][0]), "weights": [0, 0.05, 0, 0.1]},
        "lateral": {"features": list(HEADS["lateral"][0]), "weights": [-0.1, 0.6, 0.6]}}}))
    old = make_policy(str(p), env)
    assert np.allclose(old.weights["depth"], [0.1, -1.0, -0.3, -0.1, 0.0, 0.0])
    bad = json.loads(p.read_text())
    bad["heads"]["depth"]["features"] = ["width_gap", "bias"]  # out of order
    bad["heads"]["depth"]["weights"] = [1.0, 0.0]
    p.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="in that order"):
        make_policy(str(p), env)


def test_a_fit_can_be_restricted_to_named_features() -> None:
    heads = ("depth", "dl_gain")
    m = free_mask(heads, False, ("depth.bias", "dl_gain.free_end"))
    names = [f"{h}.{f}" for h in heads for f in HEADS[h][0]]
    assert [n for n, free in zip(names, m) if free] == ["depth.bias", "dl_gain.free_end"]
    assert [n for n, free in zip(names, free_mask(heads, True)) if not free] == \
        ["depth.bias", "depth.iteration"]
    with pytest.raises(InputError, match="unknown"):
        free_mask(heads, False, ("ends.bias",))  # not a feature of the fitted heads
    with pytest.raises(ConfigError, match="unknown"):
        train_residual(ResidualTrainConfig(features=("depth.nope",)), "/nonexistent/x.json")


def test_model_files_round_trip_and_bad_ones_are_refused(tmp_path: Path, faithful_obs) -> None:
    env, obs = faithful_obs
    theta = np.linspace(-0.3, 0.3, n_weights())
    p = tmp_path / "m.json"
    p.write_text(json.dumps(to_json(theta, {"command": "test"})))
    pol = make_policy(str(p), env)
    assert isinstance(pol, ResidualILCPolicy)
    assert all(np.allclose(pol.weights[k], v, atol=1e-6)
               for k, v in split_weights(theta).items())  # the file keeps 6 decimals
    data = json.loads(p.read_text())
    for field, value, match in (("kind", "ppo", "not a residual model"),
                                ("heads", {"depth": {}, "nope": {}}, "field 'heads'"),
                                ("heads", {}, "field 'heads'"),
                                ("base", 3, "field 'base'")):
        bad = dict(data, **{field: value})
        p.write_text(json.dumps(bad))
        with pytest.raises(InputError, match=match):
            make_policy(str(p), env)
    bad = json.loads(json.dumps(data))
    bad["heads"]["ends"]["weights"] = [0.1, "x", 0.0, 0.0]
    p.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="heads.ends.weights"):
        make_policy(str(p), env)
    bad["heads"]["ends"]["weights"] = [0.1, 0.0, 0.0]
    p.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="expected 4 finite"):
        make_policy(str(p), env)
    p.write_text("{not json")
    with pytest.raises(InputError, match="cannot read"):
        make_policy(str(p), env)


def test_episode_cost_orders_fewer_executions_then_failures() -> None:
    cfg = ResidualTrainConfig()
    fast = episode_cost({"success": True, "executions": 3, "f1": 0.9}, 10, cfg)
    slow = episode_cost({"success": True, "executions": 5, "f1": 0.95}, 10, cfg)
    failed = episode_cost({"success": False, "executions": 10, "f1": 0.95}, 10, cfg)
    assert fast < slow < failed
    with pytest.raises(ConfigError, match="popsize"):
        ResidualTrainConfig(popsize=2)
    with pytest.raises(ConfigError, match="generations"):
        ResidualTrainConfig(generations=0)
    # a median target is a threshold: past exec_target each execution costs over_cost more
    steep = ResidualTrainConfig(f1_weight=60.0, over_cost=1.0)
    two = episode_cost({"success": True, "executions": 2, "f1": 0.84}, 10, steep)
    three = episode_cost({"success": True, "executions": 3, "f1": 0.86}, 10, steep)
    flat = ResidualTrainConfig(f1_weight=60.0)
    assert two < three  # +0.02 F1 no longer pays for a third execution
    assert episode_cost({"success": True, "executions": 3, "f1": 0.86}, 10, flat) < \
        episode_cost({"success": True, "executions": 2, "f1": 0.84}, 10, flat)
    with pytest.raises(ConfigError, match="over_cost"):
        ResidualTrainConfig(over_cost=-1.0)


def test_an_interrupted_fit_goes_on_to_the_uninterrupted_fits_weights(tmp_path: Path) -> None:
    """A fit killed after its 2nd generation and run again with the same command continues
    from its state file and ends where a run without the interruption ends; a state file of
    other settings is refused, and the finished fit removes its own."""
    from agents.learned.residual_train import checkpoint_path

    cfg = ResidualTrainConfig(env_id="robodraw/DrawTrain-v0", generations=3, popsize=4,
                              episodes=2, val_episodes=1, sigma0=0.2, seed=3)
    whole = json.loads(train_residual(cfg, tmp_path / "whole.json", command="t").read_text())
    assert not checkpoint_path(tmp_path / "whole.json").exists()

    class Killed(Exception):
        pass

    def kill_after_two(msg: str) -> None:
        if msg.startswith("gen 1:"):
            raise Killed(msg)

    out = tmp_path / "cut.json"
    with pytest.raises(Killed):
        train_residual(cfg, out, command="t", log=kill_after_two)
    assert checkpoint_path(out).is_file() and not out.exists()
    other = ResidualTrainConfig(**{**cfg.__dict__, "sigma0": 0.3})
    with pytest.raises(ConfigError, match="other settings"):
        train_residual(other, out, command="t")
    said: list[str] = []
    cut = json.loads(train_residual(cfg, out, command="t", log=said.append).read_text())
    assert "going on from generation 2" in said[0]
    assert cut["heads"] == whole["heads"]
    assert [g["seeds"] for g in cut["curve"]] == [g["seeds"] for g in whole["curve"]]
    assert [g["mean"] for g in cut["curve"]] == [g["mean"] for g in whole["curve"]]
    assert not checkpoint_path(out).exists()


def test_a_training_run_writes_a_loadable_model_with_its_whole_record(tmp_path: Path) -> None:
    cfg = ResidualTrainConfig(env_id="robodraw/DrawTrain-v0", generations=2, popsize=4,
                              episodes=2, val_episodes=2, sigma0=0.1)
    out = train_residual(cfg, tmp_path / "r.json", command="pytest")
    data = json.loads(out.read_text())
    assert data["command"] == "pytest" and data["config"]["popsize"] == 4
    assert set(data) == set(RECORD_KEYS)  # the keys a shipped file may hold (tests/test_train.py)
    assert len(data["curve"]) == 2 and all(len(g["seeds"]) == 2 for g in data["curve"])
    assert data["curve"][0]["seeds"] != data["curve"][1]["seeds"]  # new episodes each generation
    assert {"base", "residual"} <= set(data["validation"])
    assert all({"base_cost", "base", "best_cost"} <= set(g) for g in data["curve"])
    env = gym.make("robodraw/DrawTrain-v0").unwrapped
    pol = make_policy(str(out), env)
    o, _ = env.reset(seed=0)
    assert pol.predict(o).shape == env.action_space.shape
    # the same seed gives the same weights (CMA-ES and the episodes are seeded)
    again = train_residual(cfg, tmp_path / "r2.json", command="pytest")
    assert json.loads(again.read_text())["heads"] == data["heads"]


def test_a_residual_on_the_slot_model_trains_over_both_preliminary_depths(tmp_path: Path) -> None:
    cfg = ResidualTrainConfig(env_id="robodraw/DrawTrain-v0", generations=1, popsize=4,
                              episodes=2, val_episodes=2, sigma0=0.2, base=SLOT_MODEL,
                              heads=("depth", "dl_gain"), f1_weight=20.0, fixed_point=True,
                              variants=({"z_start": "fixed"}, {"z_start": "calibrated"}))
    data = json.loads(train_residual(cfg, tmp_path / "s.json", command="pytest").read_text())
    assert data["base"] == SLOT_MODEL and set(data["heads"]) == {"depth", "dl_gain"}
    depth = dict(zip(data["heads"]["depth"]["features"], data["heads"]["depth"]["weights"]))
    assert depth["bias"] == 0 and depth["iteration"] == 0  # held: off the fixed point
    assert depth["width_gap"] != 0 and depth["late_gap"] != 0  # fitted
    assert data["algo"] == f"CMA-ES (residual on {SLOT_MODEL})"
    env = gym.make("robodraw/DrawTrain-v0").unwrapped
    pol = make_policy(str(tmp_path / "s.json"), env)
    assert pol.base is not None and not pol.weights["lateral"].any()
    with pytest.raises(ConfigError, match="heads"):
        ResidualTrainConfig(heads=("depth", "nope"))
    with pytest.raises(ConfigError, match="base"):
        ResidualTrainConfig(base="model.pt")


def test_a_resumed_training_starts_from_the_model_and_keeps_its_record(tmp_path: Path) -> None:
    cfg = ResidualTrainConfig(env_id="robodraw/DrawTrain-v0", generations=1, popsize=4,
                              episodes=1, val_episodes=1, sigma0=1e-9)
    theta = np.linspace(-0.2, 0.2, n_weights(ILC_HEADS))
    start = tmp_path / "start.json"
    start.write_text(json.dumps(to_json(theta, {"command": "stage 1", "stages": []}, ILC_HEADS)))
    out = train_residual(cfg, tmp_path / "s2.json", command="stage 2", resume=start)
    data = json.loads(out.read_text())
    got = np.concatenate([data["heads"][h]["weights"] for h in ILC_HEADS])
    assert np.allclose(got, theta, atol=1e-5)  # a vanishing step: still the start's weights
    assert data["resumed_from"] == str(start)
    assert [s["command"] for s in data["stages"]] == ["stage 1"]
    # a fit of some features only: the others keep the resumed file's weights, not 0
    some = ResidualTrainConfig(env_id="robodraw/DrawTrain-v0", generations=1, popsize=4,
                               episodes=1, val_episodes=1, sigma0=0.3,
                               features=("depth.bias", "lateral.bias"))
    data = json.loads(train_residual(some, tmp_path / "s3.json", resume=start).read_text())
    got = np.concatenate([data["heads"][h]["weights"] for h in ILC_HEADS])
    moved = free_mask(ILC_HEADS, False, some.features)
    assert np.allclose(got[~moved], theta[~moved], atol=1e-6)
    (tmp_path / "bad.json").write_text(json.dumps({"heads": {"depth": {"weights": [1]}}}))
    with pytest.raises(ConfigError, match="heads.depth.features"):
        train_residual(cfg, tmp_path / "x.json", resume=tmp_path / "bad.json")
    (tmp_path / "bad.json").write_text("[1, 2")
    with pytest.raises(ConfigError, match="cannot read a residual model"):
        train_residual(cfg, tmp_path / "x.json", resume=tmp_path / "bad.json")


@pytest.mark.parametrize("name", ["residual_ilc.json", "residual_slot.json", "residual_slot_dl.json"])
def test_resume_and_load_read_a_model_file_alike(name: str) -> None:
    """One reader of the format: ``--resume`` starts from exactly the weights a loaded policy
    acts with (the shipped files, one of them older than some features)."""
    from agents.learned.residual_train import _resumed

    path = Path(__file__).resolve().parents[1] / "agents" / "learned" / "models" / name
    env = gym.make("robodraw/DrawTrain-v0").unwrapped
    pol = ResidualILCPolicy.load(path, env)
    heads = tuple(h for h in pol.weights if pol.weights[h].any())
    theta, stages = _resumed(path, heads)
    assert np.array_equal(theta, np.concatenate([pol.weights[h] for h in heads]))
    assert stages[-1]["model"] == str(path)
    # a head the file lacks starts at zero, so the fit starts from the file's own policy
    more = ("depth", "ends", "lateral", "dl_gain")
    theta2, _ = _resumed(path, more)
    start = split_weights(theta2, more)
    for h in more:
        assert np.array_equal(start[h], pol.weights[h])


def test_the_gain_scan_sets_the_gains_it_names() -> None:
    """``benchmarks/residual_gain_scan.py``'s grid points: the ``dl_gain`` head gives exactly
    the junction and free-end gains asked for, and a gain out of the head's bound is refused."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "residual_gain_scan.py"
    spec = importlib.util.spec_from_file_location("residual_gain_scan", path)
    assert spec is not None and spec.loader is not None
    scan = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(scan)
    bound = HEADS["dl_gain"][1]
    for gj, gf in ((0.6, 0.6), (0.8, 1.0), (1.0, 0.68)):
        w = np.asarray(scan.gain_weights(gj, gf))
        names = HEADS["dl_gain"][0]
        at = {kind: np.exp(bound * np.tanh(w @ np.array([1.0 if n == "bias" else
                                                        kind if n == "free_end" else 0.0
                                                        for n in names])))
              for kind in (0.0, 1.0)}
        assert at[0.0] == pytest.approx(gj) and at[1.0] == pytest.approx(gf)
    with pytest.raises(SystemExit, match="gain"):
        scan.gain_weights(0.2, 1.0)


def test_one_file_acts_as_each_tasks_own_model() -> None:
    """The shipped bundle (``corrector.json``) is each task's model: on the thesis's task it
    acts exactly as the free-end residual on the slot model, on the faithful task exactly as
    the residual on ILC, over a whole episode; and it holds those files' current content."""
    models = Path(__file__).resolve().parents[1] / "agents" / "learned" / "models"
    data = json.loads((models / "corrector.json").read_text())
    for task, name in (("junctions", "residual_slot_fe.json"), ("strokes", "residual_ilc.json")):
        assert data["tasks"][task] == json.loads((models / name).read_text()), task
    for env, own in ((gym.make("robodraw/Draw-v0", canvas_px=192, j_max=24, obs_size=64,
                               split="val").unwrapped, "residual_slot_fe.json"),
                     (_faithful(split="val"), "residual_ilc.json")):
        one = make_policy(str(models / "corrector.json"), env)
        ref = make_policy(str(models / own), env)
        obs, _ = env.reset(seed=7003)
        one.reset()
        ref.reset()
        for _ in range(3):
            a = one.predict(obs)
            assert np.array_equal(a, ref.predict(obs))
            obs, _, term, trunc, _ = env.step(a)
            if term or trunc:
                break
        env.close()


def test_a_bundle_names_its_tasks(tmp_path: Path) -> None:
    from agents.learned.residual import bundle, task_of

    env = gym.make("robodraw/DrawTrain-v0").unwrapped
    assert task_of(env) == "junctions"
    fe = json.loads((Path(__file__).resolve().parents[1] / "agents" / "learned" / "models"
                     / "residual_ilc.json").read_text())
    p = tmp_path / "only_strokes.json"
    p.write_text(json.dumps(bundle({"strokes": fe}, {"strokes": "x.json"})))
    with pytest.raises(InputError, match=r"tasks.*'junctions'"):
        ResidualILCPolicy.load(p, env)
    with pytest.raises(InputError, match="tasks: expected some of"):
        bundle({"thesis": fe}, {"thesis": "x.json"})
    with pytest.raises(InputError, match="y.json: not a residual model"):
        bundle({"strokes": {"kind": "other"}}, {"strokes": "y.json"})
    p.write_text(json.dumps({"kind": "residual_tasks", "tasks": {"junctions": {"kind": "x"}}}))
    with pytest.raises(InputError, match=r"tasks.junctions: not a residual model"):
        ResidualILCPolicy.load(p, env)
