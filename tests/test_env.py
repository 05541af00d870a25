"""The env contract: spaces, checkers, determinism, pickling, child processes, rendering."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robodraw_env
from robodraw_core.errors import ConfigError
from robodraw_env import ENV_IDS

# Warnings check_env may raise that are expected here: the overlap image is channel-first.
ALLOWED_WARNINGS = ("channel",)


def _make(env_id: str = "robodraw/DrawTrain-v0", **kw):
    return gym.make(env_id, **kw)


def test_registration_is_idempotent():
    robodraw_env.register_envs()
    robodraw_env.register_envs()
    assert set(ENV_IDS) <= set(gym.registry)
    assert "robodraw/Draw-v0" in ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    env = _make(env_id).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    for w in caught:
        msg = str(w.message)
        assert "not within the observation space" not in msg, msg
        assert any(a in msg for a in ALLOWED_WARNINGS) or w.category is not UserWarning, msg
    env.close()


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = _make().unwrapped
    sb3_check(env, warn=True)
    env.close()


def _rollout(env_id: str, seed: int, steps: int = 3):
    env = _make(env_id)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(99)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    env.close()
    return out, rewards


@pytest.mark.parametrize("env_id", ["robodraw/DrawTrain-v0", "robodraw/Draw-v0"])
def test_same_seed_same_rollout(env_id):
    a, ra = _rollout(env_id, 7)
    b, rb = _rollout(env_id, 7)
    c, _ = _rollout(env_id, 8)
    assert ra == rb
    for x, y in zip(a, b):
        for k in x:
            np.testing.assert_array_equal(x[k], y[k])
    assert any(not np.array_equal(x["overlap"], y["overlap"]) for x, y in zip(a, c))


def test_observation_in_space_and_bounded():
    env = _make()
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for _ in range(2):
        obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)
    for key in ("nodes", "globals"):
        space = env.observation_space[key]
        assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
    assert obs["overlap"].shape[1] >= 64
    env.close()


def test_pickle_round_trip():
    env = _make().unwrapped
    env.reset(seed=0)
    clone = pickle.loads(pickle.dumps(env))
    obs, *_ = clone.step(np.zeros(clone.action_space.shape, np.float32))
    assert clone.observation_space.contains(obs)


def test_subproc_vec_env_child_process():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("robodraw_env:robodraw/DrawTrain-v0", n_envs=2, seed=0,
                        vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "spawn"})
    obs = venv.reset()
    assert obs["overlap"].shape[0] == 2
    obs, rewards, dones, infos = venv.step(np.zeros((2, *venv.action_space.shape), np.float32))
    assert rewards.shape == (2,) and "executions" in infos[0]
    venv.close()


def test_render_modes():
    env = _make(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    env.close()
    plain = _make()
    plain.reset(seed=0)
    assert plain.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        robodraw_env.env.RoboDrawEnv(render_mode="human")


def test_bad_actions_are_refused():
    env = _make()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    bad = np.zeros(env.action_space.shape, np.float32)
    bad[0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.step(bad)


def test_too_many_nodes_are_merged_not_dropped(small_drawing):
    env = _make(j_max=3).unwrapped
    obs, info = env.reset(seed=0, options={"drawing": small_drawing})
    assert info["nodes"] > 3 and info["nodes_merged"] == info["nodes"] - 3
    merged_ids = sorted(i for slot in env.slots for i in slot)
    assert merged_ids == sorted(j.id for j in env.plan.junctions)
    assert obs["nodes"][:, 0].sum() == 3
    strict = _make(j_max=3, node_overflow="error").unwrapped
    with pytest.raises(ConfigError, match="j_max"):
        strict.reset(seed=0, options={"drawing": small_drawing})


def test_truncates_at_iteration_budget():
    env = _make(max_iterations=2, min_iou=1.0)  # min_iou 1.0: never accepted
    env.reset(seed=0)
    _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
    assert not term and trunc and info["reason"] == "iteration budget"


def test_config_errors_are_specific():
    with pytest.raises(ConfigError, match="z_initial_mm"):
        _make(z_initial_mm=-50.0)
    with pytest.raises(ConfigError, match="unknown key"):
        _make(j_maxx=3)


def test_resume_continues_like_the_uninterrupted_run(small_drawing):
    """The observation's previous z / width ratio come from the history, which must survive
    ``get_state()`` → ``reset(options={"resume": ...})``, as the run log's resume does."""
    import json

    options = {"drawing": small_drawing}
    env = _make(max_iterations=6, min_iou=1.0).unwrapped  # never accepted

    def deeper(dz: float) -> np.ndarray:
        a = np.zeros(env.action_space.shape, np.float32)
        a[0] = dz
        return a

    env.reset(seed=3, options=options)
    env.step(deeper(-0.2))
    obs_then, *_ = env.step(deeper(-0.2))
    state = json.loads(json.dumps(env.get_state()))
    state["rectified"] = env.episode.rectified.copy()
    obs_next, reward_next, *_ = env.step(deeper(-0.3))

    resumed = _make(max_iterations=6, min_iou=1.0).unwrapped
    obs_resumed, _ = resumed.reset(seed=3, options={**options, "resume": state})
    obs_after, reward_after, *_ = resumed.step(deeper(-0.3))
    for key in obs_then:
        np.testing.assert_array_equal(obs_resumed[key], obs_then[key], err_msg=key)
        np.testing.assert_array_equal(obs_after[key], obs_next[key], err_msg=key)
    assert reward_after == reward_next

    # a state written without the history still resumes
    old = {k: v for k, v in state.items() if k != "history"}
    obs_old, _ = _make(max_iterations=6, min_iou=1.0).unwrapped.reset(
        seed=3, options={**options, "resume": old})
    assert resumed.observation_space.contains(obs_old)
