"""``robodraw calibrate --fit-tuft`` and ``robodraw run --precompensate``: from a photo, on the
simulator, and on the grblHAL emulator over a real pty with a folder camera."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from robodraw.cli import main
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig
from robodraw_env.sim.tuft_sheet import TuftSheet, sheet_plan
from robodraw_env.sim.twin import TwinExecutor
from tests.hardware_helpers import emulator


def test_fit_tuft_refuses_an_unreadable_or_blurred_photo(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "sheet.png"
    bad.write_bytes(b"not a png")
    assert main(["calibrate", "--fit-tuft", str(bad)]) == 2
    assert "not a readable image" in capsys.readouterr().err
    sheet = tmp_path / "blank.png"
    assert main(["calibrate", "--fit-tuft", "--fit-budget", "1", "--sheet", str(sheet),
                 "--out", str(tmp_path / "t.yaml")]) == 0
    capsys.readouterr()
    img = cv2.imread(str(sheet))  # the sheet as it should be drawn: marks, 1 mm strokes
    cv2.imwrite(str(bad), cv2.GaussianBlur(img, (0, 0), 9.0))
    assert main(["calibrate", "--fit-tuft", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "refused" in err and ("blurred" in err or "not rectified" in err)


def _profile(tmp: Path, port: str, frames: Path) -> Path:
    from hardware.emulated_episode import EXAMPLE_PROFILE

    doc = yaml.safe_load(EXAMPLE_PROFILE.read_text())
    doc["serial"].update(port=port, reply_timeout_s=2.0, connect_timeout_s=1.0)
    doc["camera"] = {"kind": "folder", "source": str(frames)}
    doc["log_dir"] = str(tmp / "wire")
    p = tmp / "robot.yaml"
    p.write_text("# the test rig\n" + yaml.safe_dump(doc))
    return p


def test_on_the_emulator_the_robot_fits_its_twin_then_runs_pre_compensated(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``calibrate --backend hardware --fit-tuft`` draws the tuft sheet on the controller,
    photographs it (the folder camera serves the sheet as a known brush drew it), fits the
    twin and records it in the profile; ``run tiger --backend hardware --precompensate 5``
    then rehearses on that twin, and the robot's first program already presses to the
    rehearsed depth rather than the preliminary z = 0."""
    import gymnasium as gym

    import robodraw_env  # noqa: F401
    from hardware.hardware_executor import HardwareExecutor
    from hardware.profile import load_profile
    from hardware.sheet import render_sheet
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    frames = tmp_path / "frames"
    frames.mkdir()
    brush = replace(BrushParams.from_config(BrushConfig()), width_per_mm=1.1)
    with emulator(time_scale=0.005) as emu:
        prof = _profile(tmp_path, emu.port, frames)
        ex = HardwareExecutor(load_profile(prof))
        plan = sheet_plan(TuftSheet())
        twin = TwinExecutor(brush, ex.twin_sim_config())
        twin.reset(np.random.default_rng(0))
        ink = twin.execute(plan, np.random.default_rng(0)).ink
        cv2.imwrite(str(frames / "a_sheet.png"), render_sheet(ex.layout_for(plan), ink=ink))
        assert main(["calibrate", "--backend", "hardware", "--hardware-profile", str(prof),
                     "--fit-tuft", "--fit-budget", "12", "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["evaluations"] >= 1 and out["errors_mm"]["width"] < 0.15
        assert out["brush"]["width_per_mm"] == pytest.approx(1.1, rel=0.15)
        text = prof.read_text()
        assert text.startswith("# the test rig") and re.search(r"(?m)^twin_brush: robot\.twin\.yaml", text)
        assert load_profile(prof).twin_brush.endswith("robot.twin.yaml")
        assert (tmp_path / "robot.twin.yaml").is_file()
        (frames / "a_sheet.png").unlink()
        # the tiger's photos: the target as drawn, on the robot's sheet
        d = load_image_drawing(bundled_drawing_path("tiger"))
        probe = gym.make("robodraw/Draw-v0").unwrapped
        layout = HardwareExecutor(load_profile(prof)).layout_for(probe.plan_for(d))
        probe.close()
        for k in range(2):
            cv2.imwrite(str(frames / f"b{k:03d}.png"), render_sheet(layout, ink=d.ink))
        code = main(["run", "tiger", "--backend", "hardware", "--hardware-profile", str(prof),
                     "--precompensate", "5", "--policy", "proportional-tuned",
                     "--max-iterations", "2", "--out", str(tmp_path / "run"), "--json"])
        summary = json.loads(capsys.readouterr().out)
        assert code == 0, summary
    assert summary["iterations"] >= 1 and summary["twin_executions"] >= 2
    program = (tmp_path / "wire" / "execution_001.nc").read_text()
    zs = [float(z) for z in re.findall(r"G1[^\n]*Z(-?\d+\.?\d*)", program)]
    assert min(zs) < -0.5  # pressed as rehearsed (the preliminary scheme draws at z = 0)
