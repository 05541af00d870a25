"""The hardware executor inside the env and behind ``--backend hardware`` (emulator over a pty)."""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401  (registers the env ids)
from hardware.capture import FolderCamera
from hardware.emulator import ProtocolEmulator
from hardware.hardware_executor import HardwareExecutor
from hardware.sheet import render_sheet
from planners.types import Drawing
from robodraw.commands._env import make_env
from robodraw_core.errors import ConfigError
from robodraw_env.corpus import SyntheticSpec, synthetic_drawing
from tests.hardware_helpers import emulator, profile_for


def _env(emu: ProtocolEmulator, frames: Path) -> gym.Env:
    ex = HardwareExecutor(profile_for(emu.port), camera=FolderCamera(frames, loop=True))
    return gym.make("robodraw/Draw-v0", executor=ex, rectification="vision", canvas_px=128,
                    max_iterations=3)


def _drawing_and_frame(env: gym.Env, frames: Path, seed: int) -> Drawing:
    """A drawing, and what the camera sees after a perfect execution of it (the target ink on
    the marked sheet, straight down) as the folder camera's frame."""
    d = synthetic_drawing(np.random.default_rng(seed), SyntheticSpec(size=128, min_strokes=3, max_strokes=4))
    u = env.unwrapped
    layout = u.executor.layout_for(u.plan_for(d))
    cv2.imwrite(str(frames / "f01.png"), render_sheet(layout, ink=d.ink))
    return d


def test_env_step_on_hardware_uses_the_vision_pipeline(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    frames.mkdir()
    with emulator() as emu:
        env = _env(emu, frames)
        _, info0 = env.reset(seed=1, options={"drawing": _drawing_and_frame(env, frames, 1)})
        assert info0["iou"] > 0.9  # markers found, H from the picture, the target ink recovered
        n_reset = len(emu.motion_lines())
        obs, _, _, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not truncated or info["reason"] == "iteration budget"
        assert info["iou"] > 0.9
        assert len(emu.motion_lines()) == 2 * n_reset > 0  # reset and step each drew the plan
        assert emu.position[2] == env.unwrapped.executor.profile.motion.pen_up_z_mm
        assert obs["overlap"].shape[0] == 3
        env.close()


def test_port_vanishing_mid_episode_truncates_with_the_reason(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    frames.mkdir()
    with emulator() as emu:
        env = _env(emu, frames)
        env.reset(seed=2, options={"drawing": _drawing_and_frame(env, frames, 2)})
        emu.vanish_after(3)
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert truncated and not terminated
        reason = info["reason"]
        assert reason.startswith("executor aborted: connection lost")
        assert emu.port in reason and "in flight" in reason
        env.close()


def test_cli_builds_the_hardware_executor_from_a_profile(tmp_path: Path) -> None:
    frames = tmp_path / "frames"
    frames.mkdir()
    with emulator() as emu:
        prof = tmp_path / "robot.yaml"
        prof.write_text(f"serial: {{port: {emu.port}, reply_timeout_s: 1.0, connect_timeout_s: 0.5}}\n"
                        f"camera: {{kind: folder, source: {frames}}}\n")
        ns = argparse.Namespace(backend="hardware", hardware_profile=str(prof), config=None,
                                env_id="robodraw/Draw-v0", seed=0, max_iterations=2)
        env = make_env(ns)
        ex = env.unwrapped.executor
        assert isinstance(ex, HardwareExecutor) and ex.profile.serial.port == emu.port
        assert env.unwrapped.config.rectification == "vision"
        assert isinstance(ex.camera, FolderCamera)
        env.close()
    ns.hardware_profile = None
    with pytest.raises(ConfigError, match="--hardware-profile"):
        make_env(ns)
