"""SB3 training runs end to end and the saved model acts through the Policy protocol."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.learned.sb3_policy import SB3Policy
from agents.learned.train import load_hyperparams, train
from agents.policy import make_policy
from configs import CONFIG_DIR
from robodraw_core.errors import ConfigError, InputError


def test_train_saves_a_loadable_policy(tmp_path):
    path = train("robodraw/DrawTrain-v0", tmp_path, CONFIG_DIR / "hyperparams" / "ppo.yaml",
                 timesteps=64, seed=0)
    env = gym.make("robodraw/DrawTrain-v0")
    policy = make_policy(str(path), env)
    assert isinstance(policy, SB3Policy)
    obs, _ = env.reset(seed=0)
    a = policy.predict(obs)
    assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1.0 + 1e-6)


def test_hyperparams_are_checked(tmp_path):
    p = tmp_path / "hp.yaml"
    p.write_text("robodraw/DrawTrain-v0:\n  n_envs: 1\n  learnin_rate: 0.1\n")
    with pytest.raises(ConfigError, match="learnin_rate"):
        load_hyperparams(p, "robodraw/DrawTrain-v0")
    with pytest.raises(ConfigError, match="no hyper-parameters"):
        load_hyperparams(p, "robodraw/Draw-v0")
    p.write_text("robodraw/DrawTrain-v0:\n  n_steps: 8\nrobodraw:\n  robodraw/DrawTrain-v0:\n"
                 "    env_kwargs: {max_iterations: 3}\n")
    hp, project = load_hyperparams(p, "robodraw/DrawTrain-v0")
    assert hp == {"n_steps": 8} and project["env_kwargs"] == {"max_iterations": 3}
    p.write_text("robodraw/DrawTrain-v0:\n  eval_freq: 8\n")  # a project key in the zoo's section
    with pytest.raises(ConfigError, match="robodraw train's own keys"):
        load_hyperparams(p, "robodraw/DrawTrain-v0")


def test_corrupt_model_is_a_clear_error(tmp_path):
    bad = tmp_path / "m.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="m.zip"):
        SB3Policy(bad)


def test_slot_policy_with_behaviour_cloning_trains_and_resumes(tmp_path):
    hp = tmp_path / "slot.yaml"
    hp.write_text(
        "robodraw/DrawTrain-v0:\n  policy: SlotPolicy\n  n_envs: 1\n  n_timesteps: 64\n"
        "  n_steps: 32\n  batch_size: 32\n  n_epochs: 1\nrobodraw:\n  robodraw/DrawTrain-v0:\n"
        "    env_kwargs: {split: train}\n    bc_episodes: 3\n    bc_epochs: 2\n"
        "    checkpoint_freq: 32\n")
    path = train("robodraw/DrawTrain-v0", tmp_path / "a", hp, seed=0)
    meta = __import__("json").loads((tmp_path / "a" / "model.json").read_text())
    assert meta["bc_samples"] >= 3 and meta["wall_s"] > 0
    from agents.learned.train import RECORD_KEYS

    assert set(meta) <= set(RECORD_KEYS)  # the keys a shipped record may hold
    ckpt = sorted((tmp_path / "a" / "checkpoints").glob("*.zip"))
    assert ckpt, "checkpoints are written"
    # resume: continues from the checkpoint's step count up to the new total
    path2 = train("robodraw/DrawTrain-v0", tmp_path / "b", hp, seed=0, timesteps=128,
                  resume=ckpt[0])
    from stable_baselines3 import PPO

    assert PPO.load(str(path2)).num_timesteps >= 128
    env = gym.make("robodraw/DrawTrain-v0")
    policy = make_policy(str(path), env)
    obs, _ = env.reset(seed=1)
    assert policy.predict(obs).shape == env.action_space.shape


def test_the_shipped_model_evaluates_from_the_command_line(capsys):
    import json
    from pathlib import Path

    from robodraw.cli import main

    model = Path(__file__).resolve().parents[1] / "agents" / "learned" / "models" / "slot_ppo.zip"
    assert model.is_file() and model.stat().st_size < 5 * 2**20
    assert main(["evaluate", "--policy", str(model), "--episodes", "2", "--seed", "3",
                 "--env-id", "robodraw/DrawTrain-v0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 2 and 0.0 <= out["success_rate"] <= 1.0
    meta = json.loads(model.with_suffix(".json").read_text())
    assert meta["env_id"] == "robodraw/DrawTrain-v0" and meta["wall_s"] > 0 and meta["command"]


def test_training_is_reproducible_from_its_seed(tmp_path):
    import torch
    from stable_baselines3 import PPO

    hp = tmp_path / "slot.yaml"
    hp.write_text(
        "robodraw/DrawTrain-v0:\n  policy: SlotPolicy\n  n_envs: 1\n  n_timesteps: 64\n"
        "  n_steps: 32\n  batch_size: 32\n  n_epochs: 1\n"
        "robodraw:\n  robodraw/DrawTrain-v0: {bc_episodes: 2, bc_epochs: 1}\n")
    params = []
    for run in ("a", "b"):
        path = train("robodraw/DrawTrain-v0", tmp_path / run, hp, seed=5)
        params.append(PPO.load(str(path)).policy.state_dict())
    assert params[0].keys() == params[1].keys()
    assert all(torch.equal(params[0][k], params[1][k]) for k in params[0])


def test_the_shipped_records_hold_only_what_training_writes():
    """Every key of a shipped model's record is one ``train()`` / ``train_residual()`` writes:
    a note added by hand (a merged stage, a selection remark) would pass for a measurement."""
    import json
    from pathlib import Path

    from agents.learned.residual import BUNDLE_KEYS, BUNDLE_KIND
    from agents.learned.residual_train import RECORD_KEYS as RESIDUAL_KEYS
    from agents.learned.train import RECORD_KEYS

    models = Path(__file__).resolve().parents[1] / "agents" / "learned" / "models"
    seen = 0
    for f in sorted(models.glob("*.json")):
        data = json.loads(f.read_text())
        records = [(f.name, data)]
        if data.get("kind") == BUNDLE_KIND:  # one file for both tasks: bundle() writes it
            assert set(data) <= set(BUNDLE_KEYS), f"{f.name}: {sorted(set(data) - set(BUNDLE_KEYS))}"
            records = [(f"{f.name}: tasks.{t}", m) for t, m in data["tasks"].items()]
        for name, rec in records:
            allowed = (set(RESIDUAL_KEYS) if rec.get("kind", "").startswith("residual")
                       else set(RECORD_KEYS))
            assert set(rec) <= allowed, f"{name}: keys no code writes: {sorted(set(rec) - allowed)}"
            assert rec["command"] and rec["wall_s"] > 0, name
            seen += 1
    assert seen >= 2
