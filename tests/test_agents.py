"""Policies: the rule corrector's behaviour, the proportional baseline, success rates."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.evaluation.evaluate import evaluate
from agents.evaluation.runner import run_episode
from agents.policy import Policy, make_policy
from agents.proportional import ProportionalPolicy
from agents.rule import RulePolicy
from robodraw_env.env import GLOBAL_FEATURES, NODE_FEATURES


def _obs(too_thin=0.0, too_thick=0.0, connected=1.0, nodes=()):
    """A hand-made observation: ``nodes`` = [(kind, ok, gap_fraction), ...]."""
    g = np.zeros(len(GLOBAL_FEATURES), np.float32)
    g[GLOBAL_FEATURES.index("too_thin")] = too_thin
    g[GLOBAL_FEATURES.index("too_thick")] = too_thick
    g[GLOBAL_FEATURES.index("connected")] = connected
    g[GLOBAL_FEATURES.index("z")] = 0.85
    g[GLOBAL_FEATURES.index("width_ratio")] = 0.3
    n = np.zeros((6, len(NODE_FEATURES)), np.float32)
    for i, (kind, ok, gap) in enumerate(nodes):
        n[i, NODE_FEATURES.index("present")] = 1
        n[i, NODE_FEATURES.index("kind")] = kind
        n[i, NODE_FEATURES.index("ok")] = ok
        n[i, NODE_FEATURES.index("gap")] = gap
    return {"overlap": np.zeros((3, 64, 64), np.uint8), "nodes": n, "globals": g}


def test_policies_share_the_protocol():
    env = gym.make("robodraw/DrawTrain-v0")
    for spec in ("rule", "proportional"):
        assert isinstance(make_policy(spec, env), Policy)


def test_rule_presses_deeper_only_while_thin():
    rule = RulePolicy(dz_max_mm=0.6, dl_max_px=6.0)
    assert rule.predict(_obs(too_thin=1))[0] == pytest.approx(-0.5)  # -0.3 mm / 0.6
    assert rule.predict(_obs(too_thin=0))[0] == 0.0
    assert rule.predict(_obs(too_thick=1))[0] > 0.0


def test_rule_elongates_exactly_the_disconnected_junctions():
    rule = RulePolicy(dz_max_mm=0.6, dl_max_px=6.0)
    obs = _obs(connected=0.5, nodes=[(0, 1, 0), (0, 0, 0), (1, 0, 0.3), (0, 0, 0)])
    a = rule.predict(obs)
    np.testing.assert_allclose(a[1:5], [0.0, 0.5, 0.0, 0.5])  # 3 px / 6 px at junctions 1, 3
    assert np.all(a[5:] == 0)
    # once every junction is connected, uncovered free ends are elongated too (thesis §5.2B)
    a = rule.predict(_obs(connected=1.0, nodes=[(0, 1, 0), (1, 0, 0.3)]))
    np.testing.assert_allclose(a[1:3], [0.0, 0.5])


def test_proportional_elongates_by_the_measured_gap():
    p = ProportionalPolicy(dz_max_mm=0.6, dl_max_px=6.0)
    p.reset()
    a = p.predict(_obs(connected=0.0, nodes=[(0, 0, 0.25), (1, 0, 0.375), (0, 1, 0.0), (0, 0, 0.9)]))
    # gap fraction × 2 dl_max + 1 px margin, in units of dl_max; capped at the action bound
    np.testing.assert_allclose(a[1:5], [(3 + 1) / 6, (4.5 + 1) / 6, 0.0, 1.0], atol=1e-6)


def test_rule_on_env_goes_deeper_while_thin_and_only_touches_bad_nodes():
    env = gym.make("robodraw/DrawTrain-v0")
    rule = RulePolicy.for_env(env)
    obs, info = env.reset(seed=2)
    u = env.unwrapped
    for _ in range(4):
        before = dict(u.plan.elongation_px)
        status = u.node_status()
        bad_ends = {e for j in u.plan.junctions if not status[j.id][0] for e in j.ends}
        thin = info["assessment"]["too_thin"]
        z0 = u.plan.z_offset_mm
        junction_ok = info["junctions_connected"] == info["junctions_total"]
        obs, _, term, trunc, info = env.step(rule.predict(obs))
        changed = {k for k, v in u.plan.elongation_px.items() if v != before.get(k, 0.0)}
        assert changed <= bad_ends
        if not junction_ok:  # free ends wait until every junction is connected
            free = {e for j in u.plan.junctions if j.kind == "free_end" for e in j.ends}
            assert not (changed & free)
        if thin:
            assert u.plan.z_offset_mm < z0
        if term or trunc:
            break


@pytest.mark.slow
def test_rule_policy_success_rate_on_seeded_set():
    """Metaworld-style: the rule corrector reaches acceptance on ≥ 75 % of seeded episodes
    within 10 executions (9 of 12 here)."""
    env = gym.make("robodraw/Draw-v0", max_iterations=10)
    result = evaluate(env, RulePolicy.for_env(env), episodes=12, seed=100, policy_name="rule")
    # the brush library (sizes 0.75-1.3x) puts some episodes beyond 10 executions of the
    # rule's fixed 0.3 mm steps: the thesis's rule is a baseline, not a solved task
    assert result["success_rate"] >= 0.75, result
    assert 2 <= result["median_iterations"] <= 10


def test_episode_figures_are_consistent():
    env = gym.make("robodraw/DrawTrain-v0")
    row = run_episode(env, RulePolicy.for_env(env), seed=5)
    assert row["iterations"] == len(row["per_iteration"])
    assert row["per_iteration"][-1]["iou"] == row["final_iou"]
    if row["terminated"]:
        assert row["reason"] == "accepted" and row["per_iteration"][-1]["accepted"]


def _obs_with(**globals_: float) -> dict[str, np.ndarray]:
    from robodraw_env.env import GLOBAL_FEATURES, NODE_FEATURES

    g = np.zeros(len(GLOBAL_FEATURES), np.float32)
    for k, v in globals_.items():
        g[GLOBAL_FEATURES.index(k)] = v
    return {"globals": g, "nodes": np.zeros((4, len(NODE_FEATURES)), np.float32)}


@pytest.mark.parametrize("gain", [0.5, 1.0])
def test_proportional_dz_follows_its_formula_and_scales_with_the_gain(gain: float) -> None:
    """Δz = gain · (target ratio − measured ratio) / slope, without calibration on the first
    step (slope = ratio_per_mm), clipped into the action by dz_max_mm."""
    from agents.proportional import ProportionalPolicy

    p = ProportionalPolicy(dz_max_mm=2.0, z_min_mm=-3.0, z_max_mm=0.5, gain=gain,
                           target_width_ratio=1.1, ratio_per_mm=-0.8, calibration=None)
    p.reset()
    ratio = 0.5  # strokes half the target's width, neither flagged thin nor thick
    obs = _obs_with(z=(-0.9 + 3.0) / 3.5, width_ratio=ratio / 2.0)
    dz = float(p.predict(obs)[0]) * p.dz_max_mm
    assert dz == pytest.approx(gain * (1.1 - ratio) / -0.8, abs=1e-5)  # −0.375 / −0.75 mm
    assert dz < 0  # thinner than wanted: deeper
