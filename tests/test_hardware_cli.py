"""``robodraw hardware check`` and ``robodraw run``'s exit status on an abort, over the pty."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from robodraw.cli import main
from tests.hardware_helpers import emulator, program_log


def _profile(tmp: Path, port: str, extra: str = "") -> Path:
    p = tmp / "robot.yaml"
    p.write_text(f"serial: {{port: {port}, reply_timeout_s: 1.0, connect_timeout_s: 0.5{extra}}}\n")
    return p


def test_check_reports_a_ready_controller_and_moves_nothing(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    with emulator() as emu:
        assert main(["hardware", "check", "--hardware-profile", str(_profile(tmp_path, emu.port)), "--json"]) == 0
        rep = json.loads(capsys.readouterr().out)
        assert rep["firmware"] == "grblHAL" and rep["axes"] == "XYZAB" and rep["state"] == "Idle"
        assert rep["planner_blocks"] == 35 and rep["settings"]["$130"] == 800 and rep["ok"]
        assert emu.motion_lines() == [] and program_log(emu) == []  # only "", $I, $#, $G, $$


def test_check_lists_what_to_fix(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with emulator(axes="XYZ", settings={20: 0, 130: 500}) as emu:
        emu.set_offset("G54", (5.0, 0.0, 0.0))
        prof = _profile(tmp_path, emu.port, ", work_offsets: require_zero")
        assert main(["hardware", "check", "--hardware-profile", str(prof)]) == 1
        out = capsys.readouterr().out
        assert "axes XYZ but serial.axes is XYZAB" in out and "set serial.axes: XYZ" in out
        assert "soft limits are off ($20=0)" in out
        assert "safety.x spans 800 but $130 (X max travel) is 500" in out
        assert "work offset active (G54+G92: X5)" in out
        assert emu.motion_lines() == []


def test_check_names_the_alarm_and_its_remedy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with emulator(time_scale=0.05) as emu:
        from hardware.driver import GrblDriver

        with GrblDriver(emu.port, reply_timeout_s=1.0, connect_timeout_s=0.5) as drv:
            drv.send("G53 G0 X400 Y400")
            emu.press_reset()  # reset in motion: ALARM:3
        assert main(["hardware", "check", "--hardware-profile", str(_profile(tmp_path, emu.port))]) == 1
        out = capsys.readouterr().out
        assert "state Alarm" in out and "re-home the machine ($H)" in out


def test_run_exits_non_zero_with_the_reason_when_the_episode_aborts(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    from hardware.emulator import Faults

    frames = tmp_path / "frames"
    frames.mkdir()
    cv2.imwrite(str(frames / "f.png"), np.full((64, 64, 3), 240, np.uint8))
    camera = f"camera: {{kind: folder, source: {frames}}}\n"
    with emulator(faults=Faults(alarm_at_motion=3, alarm_code=1)) as emu:  # a limit switch, at reset
        prof = tmp_path / "robot.yaml"
        prof.write_text(f"serial: {{port: {emu.port}, reply_timeout_s: 1.0, connect_timeout_s: 0.5}}\n" + camera)
        code = main(["run", "tiger", "--backend", "hardware", "--hardware-profile", str(prof),
                     "--out", str(tmp_path / "run"), "--max-iterations", "1"])
        err = capsys.readouterr().err
        assert code == 3, err  # the exit status of a fault
        assert "execution 1 aborted: controller:" in err and "ALARM:1" in err and "re-home ($H)" in err
    with emulator(axes="XYZ") as emu:  # the 5-axis profile on a 3-axis build: refused, exit 2
        prof.write_text(f"serial: {{port: {emu.port}, reply_timeout_s: 1.0, connect_timeout_s: 0.5}}\n" + camera)
        code = main(["run", "tiger", "--backend", "hardware", "--hardware-profile", str(prof),
                     "--out", str(tmp_path / "run2")])
        err = capsys.readouterr().err
        assert code == 2 and "reports axes XYZ" in err and "serial.axes: XYZ" in err
        assert emu.motion_lines() == []


@pytest.mark.parametrize("policy", ["ilc", "agents/learned/models/residual_ilc.json",
                                    "agents/learned/models/corrector.json"])
def test_ilc_on_the_faithful_task_runs_on_the_emulator_and_its_corrections_reach_the_gcode(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], policy: str) -> None:
    """``robodraw run tiger --backend hardware --policy ilc --env-id robodraw/DrawFaithful-v0
    --max-iterations 3`` with the example profile (port, camera and wire-log folder changed):
    the camera shows the tiger drawn 4 px off and thin, so ILC moves every stroke's path and
    presses deeper — and the 3rd execution's program carries both. The same for the shipped
    learned residual on ILC, and for the one file of both tasks (``corrector.json``), which
    acts with its faithful section there."""
    import re

    import gymnasium as gym
    import yaml

    import robodraw_env  # noqa: F401
    from hardware.emulated_episode import EXAMPLE_PROFILE
    from hardware.hardware_executor import HardwareExecutor
    from hardware.profile import load_profile
    from hardware.sheet import render_sheet
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    d = load_image_drawing(bundled_drawing_path("tiger"))
    frames, wire = tmp_path / "frames", tmp_path / "wire"
    frames.mkdir()
    with emulator(time_scale=0.01) as emu:
        doc = yaml.safe_load(EXAMPLE_PROFILE.read_text())
        doc["serial"].update(port=emu.port, reply_timeout_s=2.0, connect_timeout_s=1.0)
        doc["camera"] = {"kind": "folder", "source": str(frames)}
        doc["log_dir"] = str(wire)
        prof = tmp_path / "robot.yaml"
        prof.write_text(yaml.safe_dump(doc))
        probe = gym.make("robodraw/DrawFaithful-v0").unwrapped
        layout = HardwareExecutor(load_profile(prof)).layout_for(probe.plan_for(d))
        probe.close()
        ink = cv2.erode(d.ink.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        ink = np.roll(ink, 4, axis=0)  # 4 px (0.7 mm) down the page
        for k in range(3):  # one photo per execution: the camera sees the same sheet
            cv2.imwrite(str(frames / f"f{k:03d}.png"), render_sheet(layout, ink=ink))
        code = main(["run", "tiger", "--backend", "hardware", "--hardware-profile", str(prof),
                     "--policy", str(Path(__file__).resolve().parents[1] / policy)
                     if policy.endswith(".json") else policy, "--env-id", "robodraw/DrawFaithful-v0",
                     "--max-iterations", "3", "--out", str(tmp_path / "run")])
        err = capsys.readouterr().err
        assert code == 0, err
    programs = sorted(wire.glob("execution_*.nc"))
    assert [p.name for p in programs] == [f"execution_00{k}.nc" for k in (1, 2, 3)]

    def moves(p: Path) -> list[tuple[float, float, float]]:
        out, z = [], 0.0
        for line in p.read_text().splitlines():
            w = dict(re.findall(r"([XYZ])(-?\d+\.?\d*)", line))
            z = float(w.get("Z", z))
            if line.startswith("G53 G1") and "X" in w and "Y" in w:
                out.append((float(w["X"]), float(w["Y"]), z))
        return out

    first, third = np.array(moves(programs[0])), np.array(moves(programs[2]))
    assert len(first) > 100 and len(third) > 100
    # per-stroke depths: the third execution presses deeper, and not every stroke alike
    assert third[:, 2].min() < first[:, 2].min() - 0.1
    assert len(np.unique(np.round(third[:, 2], 2))) > len(np.unique(np.round(first[:, 2], 2)))
    # lateral offsets: the path itself moved (not only its ends): the drawn points are not
    # the first execution's points
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(first[:, :2]).query(third[:, :2])
    assert np.median(dist) > 0.2  # mm


class _TigerRig:
    """The bundled tiger on the emulator through ``robodraw run``: a profile on a stable port
    name (a symlink, as udev's ``/dev/serial/by-id/…``) that can be pointed at a fresh
    controller, a folder camera whose photos are never accepted, a wire log and a run dir."""

    def __init__(self, tmp: Path, budget: int = 2) -> None:
        import gymnasium as gym

        import robodraw_env  # noqa: F401
        from hardware.hardware_executor import HardwareExecutor
        from hardware.profile import load_profile
        from hardware.sheet import render_sheet
        from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

        self.frames, self.wire, self.run = tmp / "frames", tmp / "wire", tmp / "run"
        self.port = tmp / "ttyROBOT"
        self.frames.mkdir()
        self.profile = tmp / "robot.yaml"
        self.profile.write_text(
            f"serial: {{port: {self.port}, reply_timeout_s: 1.0, connect_timeout_s: 0.5}}\n"
            f"camera: {{kind: folder, source: {self.frames}}}\nlog_dir: {self.wire}\n")
        d = load_image_drawing(bundled_drawing_path("tiger"))
        probe = gym.make("robodraw/Draw-v0").unwrapped
        layout = HardwareExecutor(load_profile(self.profile)).layout_for(probe.plan_for(d))
        probe.close()
        thin = cv2.erode(d.ink.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0  # never accepted
        for k in range(4):  # the camera's photo of each execution's sheet
            cv2.imwrite(str(self.frames / f"f{k:03d}.png"), render_sheet(layout, ink=thin))
        self.args = ["run", "tiger", "--backend", "hardware", "--out", str(self.run),
                     "--max-iterations", str(budget), "--hardware-profile", str(self.profile)]

    def plug(self, emu) -> None:
        """Point the stable port name at this controller."""
        self.port.unlink(missing_ok=True)
        self.port.symlink_to(emu.port)

    def lines(self) -> list[dict]:
        return [json.loads(x) for x in (self.run / "log.jsonl").read_text().splitlines()]

    def transcript(self, index: int) -> dict[str, bytes]:
        return {p.name: p.read_bytes() for p in self.wire.glob(f"execution_{index:03d}.*")}

    def assert_resumed(self, first: dict[str, bytes], err: str) -> None:
        """After ``--resume``: the aborted execution 1 kept, the preliminary scheme drawn
        again as execution 2, on to the budget; execution 1's wire files unchanged."""
        lines = self.lines()
        assert [x["index"] for x in lines] == [1, 2, 3], err
        assert "aborted" in lines[0] and not any("aborted" in x for x in lines[1:])
        assert lines[1]["z_mm"] == lines[0]["z_mm"]  # the preliminary scheme again, not a correction
        assert self.transcript(1) == first
        assert sorted(p.name for p in self.wire.glob("execution_*.nc")) == [
            "execution_001.nc", "execution_002.nc", "execution_003.nc"]


def _first_fault(rig: _TigerRig, err: str, code: int) -> tuple[str, dict[str, bytes]]:
    """The faulted run's common evidence: exit 3, one aborted execution, its wire files."""
    assert code == 3, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("robodraw run: execution 1 aborted: "), last
    lines = rig.lines()
    assert [x["index"] for x in lines] == [1] and "aborted" in lines[0]
    first = rig.transcript(1)
    assert set(first) == {"execution_001.nc", "execution_001.serial.jsonl"}
    return last, first


def test_a_fault_in_execution_1_ends_the_run_and_a_resume_on_a_fresh_controller_completes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A limit alarm in execution 1 of a 2-execution run: exit status 3, one (aborted)
    execution in the run directory, its wire transcript kept; a fresh controller and
    ``--resume`` draw the preliminary scheme again as execution 2 and go on to the budget,
    leaving execution 1's files as they were."""
    from hardware.emulator import Faults

    rig = _TigerRig(tmp_path)
    with emulator(faults=Faults(alarm_at_motion=3, alarm_code=1)) as emu:
        rig.plug(emu)
        code = main(rig.args)
    last, first = _first_fault(rig, capsys.readouterr().err, code)
    assert "controller:" in last and "ALARM:1" in last
    assert "may still be down" in last  # a hard limit is not unlocked: the brush stays put

    with emulator() as emu:
        rig.plug(emu)
        main([*rig.args, "--resume"])
    rig.assert_resumed(first, capsys.readouterr().err)


def test_firmware_killed_in_execution_1_ends_the_run_and_a_power_cycled_controller_resumes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The firmware dies mid-drawing (the port stays open, nothing answers): exit status 3,
    the last line says the controller stopped answering on a port that is still there and
    that the brush may still be down; after a power cycle on the same port name, ``--resume``
    completes and execution 1's transcript is as it was."""
    from hardware.emulator import Faults

    rig = _TigerRig(tmp_path)
    with emulator(faults=Faults(crash_at_motion=8)) as emu:
        rig.plug(emu)
        code = main(rig.args)
        assert emu.crashed and not emu.vanished
    last, first = _first_fault(rig, capsys.readouterr().err, code)
    assert "stopped answering" in last and "still there" in last and "is gone" not in last
    assert "COULD NOT LIFT THE BRUSH" in last and "may still be down" in last
    sent = [json.loads(x) for x in first["execution_001.serial.jsonl"].splitlines()]
    moves = [k for k, x in enumerate(sent) if x.get("dir") == "tx"
             and (" G0 " in x.get("text", "") or " G1 " in x.get("text", ""))]
    assert len(moves) == 8  # up to the line the firmware died on, which got no reply
    assert all(x.get("dir") != "rx" for x in sent[moves[-1]:])
    assert "connection lost" in sent[-1]["end"]["reason"]  # the transcript says how it ended

    with emulator() as emu:  # the controller after a power cycle: same port name, new device
        rig.plug(emu)
        main([*rig.args, "--resume"])
    rig.assert_resumed(first, capsys.readouterr().err)


def test_a_reset_in_execution_1_is_not_unlocked_and_after_homing_the_run_resumes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The operator's reset button mid-drawing: ALARM:3, the position is lost, so the run
    neither unlocks nor lifts; its last line says to re-home and that the brush may be down.
    The operator homes the machine ($H) and ``--resume`` on the same controller completes."""
    import threading
    import time

    from hardware.driver import GrblDriver

    rig = _TigerRig(tmp_path)
    with emulator(time_scale=0.05) as emu:
        rig.plug(emu)

        def press_when_moving() -> None:
            deadline = time.monotonic() + 60
            while not (emu.motion_count >= 6 and emu.state == "Run") and time.monotonic() < deadline:
                time.sleep(0.002)
            emu.press_reset()

        threading.Thread(target=press_when_moving, daemon=True).start()
        code = main(rig.args)
        last, first = _first_fault(rig, capsys.readouterr().err, code)
        assert "ALARM:3" in last and "NOT unlocked" in last and "$H" in last
        assert "may still be down" in last
        assert emu.state == "Alarm" and "$X" not in emu.log and emu.resets_in_motion == 1
        with GrblDriver(str(rig.port), reply_timeout_s=1.0, connect_timeout_s=0.5) as drv:
            drv.home()  # the operator re-homes
        assert emu.state == "Idle"
        main([*rig.args, "--resume"])
    rig.assert_resumed(first, capsys.readouterr().err)
