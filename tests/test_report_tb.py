"""Training curves: TensorBoard event files read without TensorBoard, and linked from the report."""

from __future__ import annotations

import json

import pytest

from agents.reports.compare_page import write_compare_report
from agents.reports.tensorboard import read_scalars

SummaryWriter = pytest.importorskip("torch.utils.tensorboard", reason="needs tensorboard (robodraw[rl])").SummaryWriter


def _write(log_dir, values, tag="rollout/ep_rew_mean", new_style=False):
    w = SummaryWriter(str(log_dir))
    for step, v in values:
        w.add_scalar(tag, v, step, new_style=new_style)  # what SB3's logger calls
    w.add_scalar("train/loss", 1.5, 7)
    w.close()


@pytest.mark.parametrize("new_style", [False, True])
def test_scalars_round_trip_from_the_writer_sb3_uses(tmp_path, new_style):
    vals = [(64, -1.25), (128, -0.5), (192, 0.75)]
    _write(tmp_path / "PPO_1", vals, new_style=new_style)
    s = read_scalars(tmp_path)
    assert s["rollout/ep_rew_mean"] == [(st, pytest.approx(v)) for st, v in vals]
    assert s["train/loss"] == [(7, pytest.approx(1.5))]


def test_a_torn_last_record_is_ignored(tmp_path):
    _write(tmp_path, [(1, 1.0), (2, 2.0)])
    f = next(tmp_path.glob("events.out.tfevents.*"))
    f.write_bytes(f.read_bytes()[:-7])  # training still writing
    assert read_scalars(tmp_path)["rollout/ep_rew_mean"][:1] == [(1, pytest.approx(1.0))]


def test_report_links_and_plots_the_training_curve(tmp_path):
    model = tmp_path / "train" / "model.zip"
    model.parent.mkdir()
    model.write_bytes(b"")
    _write(model.parent / "tb" / "PPO_1", [(100, 0.1), (200, 0.4)])
    doc = {"policies": [{"name": "ppo", "source": "train/model.zip",
                         "episodes": [{"seed": 0, "iterations": 2, "terminated": True, "final_iou": 0.6}]}]}
    (tmp_path / "c.json").write_text(json.dumps(doc))
    html = write_compare_report(tmp_path / "c.json").read_text()
    assert "<h2>Training</h2>" in html
    assert f"tensorboard --logdir {model.parent / 'tb'}" in html
    assert "rollout/ep_rew_mean at 200: 0.4" in html  # the curve's points, from the event file


def test_training_writes_tensorboard_logs_that_the_evaluation_report_plots(tmp_path):
    """The real path: robodraw train → model.json names its log → the evaluate JSON's report."""
    pytest.importorskip("stable_baselines3")
    import gymnasium as gym

    from agents.evaluation.evaluate import evaluate
    from agents.learned.train import train
    from agents.policy import make_policy

    hp = tmp_path / "hp.yaml"
    hp.write_text("robodraw/DrawTrain-v0:\n  n_envs: 1\n  policy: MultiInputPolicy\n  env_wrapper:\n"
                  "    - gymnasium.wrappers.FilterObservation: {filter_keys: [nodes, globals]}\n"
                  "  n_steps: 16\n  batch_size: 16\n  n_epochs: 1\n")
    model = train("robodraw/DrawTrain-v0", tmp_path / "ppo", hp, timesteps=48, seed=0)
    assert json.loads((model.parent / "model.json").read_text())["tensorboard_log"] == "tb"
    curve = read_scalars(model.parent / "tb")["rollout/ep_rew_mean"]
    assert [s for s, _ in curve] == sorted(s for s, _ in curve) and len(curve) >= 2
    env = gym.make("robodraw/DrawTrain-v0", max_iterations=2)
    res = evaluate(env, make_policy(str(model), env), 1, policy_name=str(model))
    (tmp_path / "eval.json").write_text(json.dumps(res))
    html = write_compare_report(tmp_path / "eval.json").read_text()
    step, value = curve[-1]
    assert f"rollout/ep_rew_mean at {step:g}: {value:.4g}" in html
