"""Camera sources, the missing-extra error, the emulator's own protocol checks."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from hardware.capture import FolderCamera, make_camera
from hardware.driver import GrblDriver
from hardware.faults import CameraError, ControllerError, HardwareError
from hardware.profile import CameraConfig
from robodraw.cli import main
from robodraw_core.errors import MissingExtraError
from tests.hardware_helpers import emulator


def test_folder_camera_serves_frames_in_name_order_then_says_it_is_empty(tmp_path: Path) -> None:
    for name, v in (("b.png", 200), ("a.png", 100)):
        img = np.zeros((20, 30, 3), np.uint8)
        img[..., 2] = v  # BGR red channel on disk
        cv2.imwrite(str(tmp_path / name), img)
    (tmp_path / "notes.txt").write_text("not a frame")
    cam = make_camera(CameraConfig(kind="folder", source=str(tmp_path)))
    assert isinstance(cam, FolderCamera)
    first, second = cam.capture(), cam.capture()
    assert first.shape == (20, 30, 3) and first[0, 0, 0] == 100 and second[0, 0, 0] == 200  # RGB
    with pytest.raises(CameraError, match="all 2 images served"):
        cam.capture()
    with pytest.raises(CameraError, match="not a directory"):
        FolderCamera(tmp_path / "missing")


def test_missing_pyserial_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "serial", None)  # import serial -> ModuleNotFoundError
    with pytest.raises(MissingExtraError, match=r"robodraw\[hardware\]"):
        GrblDriver("/dev/null").open()


def test_emulator_rejects_what_a_controller_would() -> None:
    with emulator() as emu, GrblDriver(emu.port, reply_timeout_s=1.0, connect_timeout_s=0.5) as drv:
        with pytest.raises(HardwareError, match="not a line the driver can verify"):
            drv.send("G1 X1..2")  # the driver itself refuses what it cannot parse
        drv.axes = None  # ... so switch its axes check off to see the controller's own answers
        for line, code in (("G1 X10", "error:22"), ("G91", "error:20"), ("G1 X1 Q3 F100", "error:20"),
                           ("G1 X1..2", "error:2"), ("$Z", "error:3")):
            with pytest.raises(ControllerError, match=code):
                drv.send(line)
            drv.send("")  # grblHAL holds an error until an empty line (or $, or reset) clears it
        drv.send("G1 X12.5 Y3 F1000")
        drv.send("X20")  # modal G1 and feed
        st = drv.wait_idle(5.0)
        assert st.idle and st.mpos[:2] == (20.0, 3.0)


def test_calibrate_on_hardware_needs_a_profile(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["calibrate", "--backend", "hardware"]) == 2
    assert "--hardware-profile" in capsys.readouterr().err


def test_home_on_connect_homes_once_before_drawing(tmp_path: Path) -> None:
    from dataclasses import replace

    from hardware.hardware_executor import HardwareExecutor
    from tests.hardware_helpers import profile_for, program_log, small_plan

    with emulator() as emu:
        prof = profile_for(emu.port)
        prof = replace(prof, serial=replace(prof.serial, home_on_connect=True))
        cv2.imwrite(str(tmp_path / "f.png"), np.full((64, 64, 3), 240, np.uint8))
        ex = HardwareExecutor(prof, camera=FolderCamera(tmp_path, loop=True))
        ex.reset(np.random.default_rng(0))
        assert program_log(emu) == ["$H"] and emu.position == emu.limits.home
        ex.execute(small_plan(), np.random.default_rng(0))
        assert emu.log.count("$H") == 1 and program_log(emu)[1] == "G21"
        ex.close()
