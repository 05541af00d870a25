"""The correction benchmark: splits, line widths, hard cases, action bounds, preliminary depth."""

from __future__ import annotations

import cv2
import gymnasium as gym
import numpy as np
import pytest
import torch

import robodraw_env  # noqa: F401
from robodraw_core.errors import InputError
from robodraw_env import splits
from robodraw_env.corpus import (
    FileCorpus,
    SyntheticCorpus,
    SyntheticSpec,
    drawing_by_id,
    generate_polylines,
)
from robodraw_env.vision.assess import _target_info


def test_generated_drawings_fall_in_one_split_each() -> None:
    rng = np.random.default_rng(0)
    for split in splits.SPLITS:
        corpus = SyntheticCorpus(SyntheticSpec(size=192, line_width_px=3), split)
        for _ in range(10):
            d = corpus.sample(rng)
            did = int(d.source.split(":")[1])
            assert splits.in_split(did, split)
            assert not any(splits.in_split(did, s) for s in splits.SPLITS if s != split)
    # the same id is the same drawing
    a, b = drawing_by_id(1234), drawing_by_id(1234)
    assert np.array_equal(a.ink, b.ink)


def test_generated_drawings_do_not_change_with_the_code() -> None:
    """Every split, tuned setting and recorded figure rests on ``drawing_by_id``: a speed-up of
    the generator must give the same drawings (pinned by the hash of their ink)."""
    import hashlib

    pinned = {7: "902a5ca6d5f8e3a4", 1234: "3b5c274872e471eb", 99991: "3a49b02b51bab803"}
    got = {i: hashlib.sha1(np.packbits(drawing_by_id(i).ink).tobytes()).hexdigest()[:16]
           for i in pinned}
    assert got == pinned


def test_files_are_split_by_name_and_an_empty_split_is_an_error(tmp_path) -> None:
    names = [f"d{i}" for i in range(30)]
    for n in names:
        cv2.imwrite(str(tmp_path / f"{n}.png"), np.full((64, 64), 255, np.uint8))
    parts = {s: {p.stem for p in FileCorpus(tmp_path, split=s).files} for s in splits.SPLITS}
    assert parts["train"] | parts["val"] | parts["test"] == set(names)
    assert not (parts["train"] & parts["test"]) and not (parts["val"] & parts["test"])
    one = tmp_path / "one"
    one.mkdir()
    key = next(n for n in names if splits.in_split(n, "train"))
    cv2.imwrite(str(one / f"{key}.png"), np.full((64, 64), 255, np.uint8))
    with pytest.raises(InputError, match="split 'test'"):
        FileCorpus(one, split="test")


def test_line_widths_vary_across_the_corpus() -> None:
    corpus = SyntheticCorpus(SyntheticSpec(line_width_px=3, line_width_px_max=12), "train")
    rng = np.random.default_rng(1)
    widths = [_target_info(corpus.sample(rng).ink).width_px for _ in range(16)]
    # 0.9 mm to 3.6 mm at 0.3 mm/px
    assert min(widths) <= 5.0 and max(widths) >= 10.0, widths


def test_the_hard_cases_are_generated() -> None:
    loops_met, parallels = 0, 0
    for seed in range(40):
        spec = SyntheticSpec(line_width_px=5)
        lines = generate_polylines(spec, np.random.default_rng(seed))
        for i, a in enumerate(lines):
            closed = np.allclose(a[0], a[-1])
            for b in lines[i + 1:]:
                d = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
                if closed and d < 1.5:
                    loops_met += 1  # a loop with a junction on it
                if 1.5 * 5 < d < 4.5 * 5 and len(a) > 2 and len(b) > 2:
                    parallels += 1
    assert loops_met >= 1 and parallels >= 1


def test_one_action_reaches_any_depth_and_covers_the_largest_gap() -> None:
    env = gym.make("robodraw/DrawTrain-v0")
    env.reset(seed=0)
    u = env.unwrapped
    c = u.config
    assert c.dz_max_mm >= c.z_max_mm - c.z_min_mm
    a = np.zeros(env.action_space.shape, np.float32)
    a[0] = -1.0
    a[1:] = 1.0
    env.step(a)
    assert u.plan.z_offset_mm == pytest.approx(c.z_min_mm)
    assert max(u.plan.elongation_px.values()) == pytest.approx(min(c.dl_max_px, c.max_elongation_px))
    assert c.dl_max_px >= 16.0  # the sim's largest gaps (pen-down ramp at shallow z) are ~12 px


def test_calibrated_start_presses_deeper_for_thicker_targets() -> None:
    starts = {}
    for w in (4, 11):
        img = np.full((192, 192), 255, np.uint8)
        cv2.line(img, (30, 60), (160, 60), 0, w)
        cv2.line(img, (90, 60), (90, 170), 0, w)
        env = gym.make("robodraw/DrawTrain-v0", z_start="calibrated", randomize=False)
        _, info = env.reset(seed=0, options={"drawing": img})
        cal = info["calibration"]
        starts[w] = info["z_mm"]
        assert cal["z_start_mm"] == pytest.approx(info["z_mm"])
        assert env.unwrapped.config.z_min_mm <= info["z_mm"] <= env.unwrapped.config.z_max_mm
    assert starts[11] < starts[4] - 0.5
    fixed = gym.make("robodraw/DrawTrain-v0")
    assert fixed.reset(seed=0)[1]["z_mm"] == 0.0  # the thesis's start stays the default


def test_an_open_crossing_is_reported_as_unfixable() -> None:
    img = np.full((192, 192), 255, np.uint8)
    cv2.line(img, (30, 96), (160, 96), 0, 5)
    cv2.line(img, (96, 30), (96, 160), 0, 5)
    env = gym.make("robodraw/DrawTrain-v0", z_initial_mm=0.5, randomize=False)  # in the air
    _, info = env.reset(seed=0, options={"drawing": img})
    assert info["junctions_connected"] < info["junctions_total"]
    assert any("no stroke end" in u["why"] for u in info.get("unfixable", []))


def test_brushes_follow_the_env_split() -> None:
    from robodraw_env.sim import library

    env = gym.make("robodraw/DrawTrain-v0", split="val")
    names = set()
    for s in range(5):
        env.reset(seed=s)
        names.add(env.unwrapped.executor.episode.brush_name)
    assert names <= {b.name for b in library.entries("brush", "val")}


def test_slot_network_is_equivariant_to_slot_order() -> None:
    from agents.learned.network import SlotActionHead, SlotExtractor

    env = gym.make("robodraw/DrawTrain-v0")
    obs, _ = env.reset(seed=0)
    fe = SlotExtractor(env.observation_space)
    head = SlotActionHead(fe.glob_dim, fe.node_dim, fe.J)
    t = {k: torch.as_tensor(v[None]) for k, v in obs.items()}
    n = int(obs["nodes"][:, 0].sum())
    assert n >= 2
    perm = np.arange(fe.J)
    perm[:n] = np.roll(np.arange(n), 1)
    tp = dict(t)
    tp["nodes"] = t["nodes"][:, perm]
    with torch.no_grad():
        a, b = head(fe(t))[0], head(fe(tp))[0]
    assert torch.allclose(a[0], b[0], atol=1e-5)  # Δz does not depend on slot order
    assert torch.allclose(a[1:][perm], b[1:], atol=1e-5)  # Δl moves with its slot


def test_a_saved_model_refuses_an_env_with_other_spaces(tmp_path) -> None:
    """An MLP is tied to the shapes it was trained on; the slot network is not (any slot
    count), so only the MLP is refused on an env with 12 slots."""
    from stable_baselines3 import PPO

    from agents.learned.network import SlotActorCriticPolicy
    from agents.policy import make_policy

    env = gym.make("robodraw/DrawTrain-v0")
    other = gym.make("robodraw/DrawTrain-v0", j_max=12)
    slot = PPO(SlotActorCriticPolicy, env, n_steps=8, batch_size=8, device="cpu")
    slot.save(str(tmp_path / "slot.zip"))
    mlp = PPO("MultiInputPolicy", env, n_steps=8, batch_size=8, device="cpu")
    mlp.save(str(tmp_path / "mlp.zip"))
    make_policy(str(tmp_path / "mlp.zip"), env)  # the same env is accepted
    with pytest.raises(InputError, match="different observation space"):
        make_policy(str(tmp_path / "mlp.zip"), other)
    obs, _ = other.reset(seed=0)
    assert make_policy(str(tmp_path / "slot.zip"), other).predict(obs).shape == (13,)
