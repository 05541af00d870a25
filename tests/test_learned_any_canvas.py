"""One learned model for every canvas, slot count, env and the robot (issue 21's tests)."""

from __future__ import annotations

import json
from collections import OrderedDict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.learned.scale import CanvasMixture, ObsScale, ScaleFreeObservation, rescale_overlap
from agents.policy import make_policy
from robodraw_core.errors import ConfigError, InputError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "agents" / "learned" / "models" / "slot_ppo.zip"


def test_the_model_trained_at_192_px_acts_on_580_px_and_on_every_env() -> None:
    """Trained on 192 px / 24 slots, the model acts on 580 px / 48 slots, the full vision
    pipeline and the faithful env (its stroke part zero), with an action of the env's size."""
    for env_id in ("robodraw/Draw-v0", "robodraw/DrawFull-v0", "robodraw/DrawTrain-v0",
                   "robodraw/DrawFaithful-v0"):
        env = gym.make(env_id)
        pol = make_policy(str(SHIPPED), env)
        obs, _ = env.reset(seed=1)
        a = pol.predict(obs)
        assert a.shape == env.action_space.shape, env_id
        j = env.unwrapped.config.j_max
        assert np.all(np.abs(a) <= 1.0) and np.all(a[1 + j:] == 0.0), env_id
        assert np.any(a[1:1 + j] != 0.0), env_id  # it elongates somewhere
        env.close()


def test_the_same_drawing_gets_the_same_action_with_permuted_and_padded_slots() -> None:
    env48 = gym.make("robodraw/Draw-v0")
    env64 = gym.make("robodraw/Draw-v0", j_max=64)
    p48, p64 = make_policy(str(SHIPPED), env48), make_policy(str(SHIPPED), env64)
    o48, _ = env48.reset(seed=2)
    o64, _ = env64.reset(seed=2)
    n = int(o48["nodes"][:, 0].sum())
    assert 3 < n < 48 and np.array_equal(o64["nodes"][:48], o48["nodes"])
    a48, a64 = p48.predict(o48), p64.predict(o64)
    assert np.allclose(a64[: 1 + n], a48[: 1 + n], atol=1e-5)  # 16 more empty slots: same
    perm = np.random.default_rng(0).permutation(n)
    shuffled = dict(o48, nodes=o48["nodes"].copy())
    shuffled["nodes"][:n] = o48["nodes"][perm]
    b = p48.predict(shuffled)
    assert b[0] == pytest.approx(a48[0], abs=1e-5)  # Δz does not depend on slot order
    assert np.allclose(b[1:1 + n], a48[1:1 + n][perm], atol=1e-5)  # Δl follows its node


def test_the_overlap_is_seen_at_the_trained_mm_per_pixel() -> None:
    # a 3 px line on a 580 px canvas and on a 192 px canvas: the same width in obs px
    widths = []
    for canvas, obs in ((580, 128), (192, 64)):
        img = np.zeros((3, canvas, canvas), np.uint8)
        img[:, :, canvas // 2 - 1: canvas // 2 + 2] = 255
        import cv2

        env_view = np.stack([cv2.resize(c, (obs, obs), interpolation=cv2.INTER_AREA) for c in img])
        scale = ObsScale(0.9)
        seen = rescale_overlap(env_view, scale.natural_px(canvas), scale.overlap_px(canvas))
        widths.append(float(seen[0].sum(axis=1).mean()) / 255.0)
    assert widths[0] == pytest.approx(widths[1], rel=0.15)
    assert ObsScale(0.9).natural_px(580) == 193 and ObsScale(0.9, min_obs_px=200).overlap_px(580) == 200
    with pytest.raises(ConfigError, match="mm_per_obs_px"):
        ObsScale(0.0)


def test_a_canvas_mixture_shares_one_space_and_draws_its_canvas_per_episode() -> None:
    mix = CanvasMixture("robodraw/DrawTrain-v0", [{"canvas_px": 192, "j_max": 24},
                                                  {"canvas_px": 288, "j_max": 36, "obs_size": 96}],
                        0.9, max_iterations=2)
    assert mix.observation_space["overlap"].shape == (3, 96, 96)
    assert mix.observation_space["nodes"].shape == (36, 9) and mix.action_space.shape == (37,)
    seen = set()
    for s in range(8):
        obs, info = mix.reset(seed=s)
        assert mix.observation_space.contains(obs)
        seen.add(info["variant"])
        obs, *_ = mix.step(np.zeros(37, np.float32))
        assert mix.observation_space.contains(obs)
    assert seen == {0, 1}
    a, _ = mix.reset(seed=3)
    b, _ = mix.reset(seed=3)
    assert all(np.array_equal(a[k], b[k]) for k in a)  # the variant and drawing from the seed
    mix.close()


def test_a_model_that_reads_other_node_features_is_refused(tmp_path: Path) -> None:
    env = gym.make("robodraw/Draw-v0")
    pol = make_policy(str(SHIPPED), env)
    from gymnasium import spaces

    other = spaces.Dict({**env.observation_space.spaces,
                         "nodes": spaces.Box(0.0, 1.0, (48, 7), np.float32)})

    class Fake:
        observation_space = other
        action_space = env.action_space
        unwrapped = env.unwrapped

    with pytest.raises(InputError, match="nodes"):
        pol.check_spaces(Fake())


def test_resume_honours_the_seed_and_records_the_stages(tmp_path: Path) -> None:
    import torch
    from stable_baselines3 import PPO

    from agents.learned.train import train

    hp = tmp_path / "slot.yaml"
    hp.write_text(
        "robodraw/DrawTrain-v0:\n  policy: agents.learned.network.SlotActorCriticPolicy\n"
        "  n_envs: 1\n  n_timesteps: 32\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 1\n"
        "robodraw:\n  robodraw/DrawTrain-v0: {env_kwargs: {max_iterations: 2}}\n")
    base = train("robodraw/DrawTrain-v0", tmp_path / "base", hp, seed=0, command="first")
    params = {}
    for seed in (1, 2, 1):
        out = tmp_path / f"r{seed}_{len(params)}"
        path = train("robodraw/DrawTrain-v0", out, hp, seed=seed, timesteps=64, resume=base)
        params[out.name] = PPO.load(str(path)).policy.state_dict()
        rec = json.loads((out / "model.json").read_text())
        assert rec["seed"] == seed and rec["stages"][0]["seed"] == 0
        assert rec["stages"][0]["command"] == "first" and rec["machine"]["cores"] >= 1
    a, b, c = (params[k] for k in sorted(params, key=lambda k: k.split("_")[1]))
    assert not all(torch.equal(a[k], b[k]) for k in a)  # --seed 2 is not --seed 1
    assert all(torch.equal(a[k], c[k]) for k in a)  # and --seed 1 twice is the same run


def test_the_hyperparameter_files_are_zoo_conf_files_for_their_algorithms() -> None:
    """Every section is what rl_zoo3 passes on: after its own keys, the arguments of the
    file's algorithm (named as the zoo names its files: sac.yaml is SAC's, tqc.yaml TQC's,
    the rest PPO's); the policy and wrappers import by dotted path; policy_kwargs fit the
    policy class."""
    import inspect

    from stable_baselines3.common.policies import BasePolicy

    from agents.learned.sb3_policy import algorithm_class
    from agents.learned.train import ZOO_KEYS, _parse_kwargs, class_by_name, env_wrappers
    from robodraw_core.configio import load_yaml

    files = sorted((ROOT / "configs" / "hyperparams").glob("*.yaml"))
    assert files
    assert {"sac.yaml", "tqc.yaml", "ppo.yaml"} <= {f.name for f in files}
    for f in files:
        algo = algorithm_class(f.stem.upper() if f.stem.upper() in ("SAC", "TQC") else "PPO")
        algo_args = set(inspect.signature(algo.__init__).parameters)
        data = load_yaml(f)
        for env_id, hp in data.items():
            if env_id == "robodraw":
                assert set(hp) <= set(data), f  # project keys only for the file's env ids
                continue
            assert env_id in robodraw_env.ENV_IDS, (f, env_id)
            rest = {k: v for k, v in hp.items() if k not in ZOO_KEYS}
            assert set(rest) <= algo_args, (f, set(rest) - algo_args)
            policy = hp["policy"]
            cls = class_by_name(policy, str(f)) if "." in policy else algo.policy_aliases[policy]
            assert issubclass(cls, BasePolicy), f
            kwargs = _parse_kwargs(hp.get("policy_kwargs", "dict()"), str(f))
            accepted = set(inspect.signature(cls.__init__).parameters)
            for klass in cls.__mro__:
                if "__init__" in vars(klass):
                    accepted |= set(inspect.signature(klass.__init__).parameters)
            assert set(kwargs) <= accepted, (f, kwargs)
            for wrapper, kw in env_wrappers(hp.get("env_wrapper")):
                assert issubclass(wrapper, gym.Wrapper), f
                assert set(kw) <= set(inspect.signature(wrapper.__init__).parameters), (f, kw)


def test_a_zoo_trained_model_evaluates_without_a_record_beside_it(tmp_path: Path) -> None:
    """rl_zoo3's layout: …/<env>_1/<env>.zip, its settings in …/<env>_1/<env>/{args,config}.yml
    (OrderedDicts, as the zoo dumps them). The model's own spaces name its observation keys and
    the config its ScaleFreeObservation; no model.json is needed."""
    import yaml
    from stable_baselines3 import PPO

    from agents.learned.network import SlotActorCriticPolicy

    run = tmp_path / "logs" / "ppo" / "robodraw-DrawTrain-v0_1"
    (run / "robodraw-DrawTrain-v0").mkdir(parents=True)
    train_env = ScaleFreeObservation(gym.make("robodraw/DrawTrain-v0", max_iterations=2), 0.9)
    model = PPO(SlotActorCriticPolicy, train_env, n_steps=16, batch_size=16, n_epochs=1, seed=0)
    model.learn(16)
    model.save(str(run / "robodraw-DrawTrain-v0.zip"))
    cfg = OrderedDict([("env_wrapper", [{"agents.learned.scale.ScaleFreeObservation":
                                         {"mm_per_obs_px": 0.9}}]),
                       ("n_envs", 1), ("policy", "agents.learned.network.SlotActorCriticPolicy")])
    args = OrderedDict([("algo", "ppo"), ("env", "robodraw/DrawTrain-v0"), ("seed", 0)])
    (run / "robodraw-DrawTrain-v0" / "config.yml").write_text(yaml.dump(cfg))
    (run / "robodraw-DrawTrain-v0" / "args.yml").write_text(yaml.dump(args))
    env = gym.make("robodraw/Draw-v0")
    pol = make_policy(str(run / "robodraw-DrawTrain-v0.zip"), env)
    assert pol.scale == ObsScale(0.9)
    obs, _ = env.reset(seed=0)
    assert pol.predict(obs).shape == env.action_space.shape

    # an MLP that reads only the node table and globals (a FilterObservation in training)
    from gymnasium.wrappers import FilterObservation

    mlp_env = FilterObservation(gym.make("robodraw/DrawTrain-v0", max_iterations=2),
                                ["nodes", "globals"])
    mlp = PPO("MultiInputPolicy", mlp_env, n_steps=16, batch_size=16, n_epochs=1, seed=0)
    mlp.learn(16)
    mlp.save(str(tmp_path / "mlp.zip"))
    small = gym.make("robodraw/DrawTrain-v0")
    pol = make_policy(str(tmp_path / "mlp.zip"), small)
    assert pol.obs_keys == ["globals", "nodes"] or set(pol.obs_keys) == {"nodes", "globals"}
    obs, _ = small.reset(seed=0)
    assert pol.predict(obs).shape == small.action_space.shape
    with pytest.raises(InputError, match="different observation"):
        make_policy(str(tmp_path / "mlp.zip"), env)  # an MLP is tied to its slot count


@pytest.mark.parametrize("model", [SHIPPED, SHIPPED.parent / "residual_slot.json",
                                   SHIPPED.parent / "residual_slot_dl.json",
                                   SHIPPED.parent / "residual_slot_fe.json",
                                   SHIPPED.parent / "corrector.json"],
                         ids=["slot_ppo", "residual_on_slot_ppo", "dl_gain_residual_on_slot_ppo",
                              "free_end_residual_on_slot_ppo", "one_file_for_both_tasks"])
def test_the_shipped_model_drives_a_3_execution_tiger_episode_on_the_emulator(model: Path) -> None:
    from hardware.emulated_episode import run_episode

    r = run_episode("tiger", time_scale=0.02, max_iterations=3, planner_blocks=100,
                    policy=lambda env: make_policy(str(model), env))
    assert len(r["executions"]) == 3 and r["reason"] == "iteration budget"
    assert all(not e["aborted"] for e in r["executions"]), [e["reason"] for e in r["executions"]]
    assert len(r["actions"]) == 2 and any(abs(x) > 1e-3 for a in r["actions"] for x in a)


def test_an_mlp_on_the_faithful_env_sends_a_zero_stroke_part(tmp_path: Path) -> None:
    """A junction-level MLP that reads only nodes and globals, trained at Draw-v0's 48 slots,
    acts on the faithful env (48 slots too): its action gets the zero stroke-level tail."""
    from gymnasium.wrappers import FilterObservation
    from stable_baselines3 import PPO

    train_env = FilterObservation(gym.make("robodraw/DrawTrain-v0", canvas_px=192, j_max=48,
                                           max_iterations=2), ["nodes", "globals"])
    mlp = PPO("MultiInputPolicy", train_env, n_steps=8, batch_size=8, n_epochs=1, seed=0)
    mlp.save(str(tmp_path / "mlp48.zip"))
    env = gym.make("robodraw/DrawFaithful-v0")
    pol = make_policy(str(tmp_path / "mlp48.zip"), env)
    obs, _ = env.reset(seed=0)
    a = pol.predict(obs)
    assert a.shape == env.action_space.shape and np.all(a[49:] == 0.0)
    env.step(a)
