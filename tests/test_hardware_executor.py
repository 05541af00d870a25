"""The hardware executor and driver against the project's emulator over a real pty."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from hardware.capture import FolderCamera
from hardware.driver import GrblDriver
from hardware.emulator import Faults, ProtocolEmulator, SoftLimits
from hardware.faults import ConnectionLost, ControllerError, HardwareError
from hardware.hardware_executor import HardwareExecutor
from hardware.program import build_program
from hardware.sheet import render_sheet
from tests.hardware_helpers import emulator as make_emulator
from tests.hardware_helpers import profile_for, program_log, small_plan

RNG = np.random.default_rng(0)


@pytest.fixture
def frames(tmp_path: Path) -> Path:
    """A folder camera's frames: the blank sheet of ``small_plan`` (straight down)."""
    d = tmp_path / "frames"
    d.mkdir()
    return d


MODES = pytest.mark.parametrize("streaming", ["ack", "buffered"])


def _executor(emu: ProtocolEmulator, frames: Path, streaming: str = "ack") -> HardwareExecutor:
    ex = HardwareExecutor(profile_for(emu.port, streaming), camera=FolderCamera(frames, loop=True))
    img = render_sheet(ex.layout_for(small_plan()))
    cv2.imwrite(str(frames / "f000.png"), img)
    return ex


@pytest.fixture
def emulator() -> Iterator[ProtocolEmulator]:
    with make_emulator() as emu:
        yield emu


@MODES
def test_plan_inside_the_envelope_streams_completely(emulator: ProtocolEmulator, frames: Path,
                                                      streaming: str) -> None:
    ex = _executor(emulator, frames, streaming)
    plan = small_plan()
    ex.reset(RNG)
    emulator.faults.reply_delay_s = 0.01  # a controller busy moving: buffered lines queue up
    start = emulator.position
    result = ex.execute(plan, RNG)
    expected = build_program(plan, ex.profile, start, axes="XYZ")
    assert not result.aborted, result.reason
    # the controller received exactly the program, motion lines included, in order
    assert program_log(emulator) == [ln.text for ln in expected.lines]
    assert result.info["final_state"] == "Idle"
    assert emulator.state == "Idle" and emulator.planned == 0
    assert emulator.motion_lines() == [ln.text for ln in expected.motion_lines]
    assert emulator.position[2] == ex.profile.motion.pen_up_z_mm  # brush up at the end
    assert result.info["lines_sent"] == len(expected.lines)
    assert result.captured.ndim == 3 and result.layout.image_size == (120, 120)
    assert result.H_true is None and result.ink is None
    assert emulator.overflows == 0  # character counting never overran the receive buffer
    assert (emulator.max_unanswered == 1) == (streaming == "ack")
    ex.close()


def test_plan_outside_the_envelope_sends_no_motion(emulator: ProtocolEmulator,
                                                   frames: Path) -> None:
    ex = _executor(emulator, frames)
    ex.reset(RNG)
    plan = small_plan()
    plan.z_offset_mm = -5.0  # deeper than max_depth_mm below the paper
    result = ex.execute(plan, RNG)
    assert result.aborted and result.reason.startswith("safety refusal")
    assert "axis Z" in result.reason and "stroke 1 (id 0)" in result.reason
    assert emulator.motion_lines() == [] and program_log(emulator) == []
    assert result.info["captured_source"] == "camera"  # the untouched sheet, for the env's H
    # one far elongation in the middle of the plan: still nothing sent, not even the strokes before
    plan = small_plan()
    plan.elongate(2, "end", 5000.0)
    result = ex.execute(plan, RNG)
    assert result.aborted and "stroke 3 (id 2)" in result.reason and "axis X" in result.reason
    assert program_log(emulator) == []
    ex.close()


def test_driver_rechecks_each_line_before_writing(emulator: ProtocolEmulator) -> None:
    ex = HardwareExecutor(profile_for(emulator.port))
    with GrblDriver(emulator.port, reply_timeout_s=1.0, connect_timeout_s=0.5,
                    envelope=ex.envelope) as drv:
        drv.send("G1 X10 Y10 F1000")
        with pytest.raises(HardwareError, match="axis X = 900"):
            drv.send("G1 X900 F1000")
    assert program_log(emulator) == ["G1 X10 Y10 F1000"]


@MODES
def test_port_vanishing_mid_program_aborts_naming_port_and_line(frames: Path,
                                                                streaming: str) -> None:
    with make_emulator(faults=Faults(vanish_at_motion=6)) as emu:
        ex = _executor(emu, frames, streaming)
        ex.reset(RNG)
        plan = small_plan()
        lines = build_program(plan, ex.profile, emu.position, axes="XYZ").lines
        result = ex.execute(plan, RNG)
        sixth = [ln for ln in lines if ln.is_motion][5]
        assert result.aborted and emu.port in result.reason
        if streaming == "ack":
            assert repr(sixth.text) in result.reason
        else:  # the oldest unacknowledged line: the sixth motion or one whose ok was lost with it
            named = [ln for ln in lines[:sixth.index + 1]
                     if f"{ln.text!r} was in flight" in result.reason]
            assert len(named) == 1
        assert "connection lost" in result.reason and "COULD NOT LIFT" in result.reason
        assert result.info["captured_source"] == "camera"  # the camera still shows the sheet
        ex.close()


def test_silent_controller_times_out_as_a_lost_connection(emulator: ProtocolEmulator) -> None:
    with GrblDriver(emulator.port, reply_timeout_s=0.2, connect_timeout_s=0.5) as drv:
        emulator.faults.silent = True
        t0 = time.monotonic()
        with pytest.raises(ConnectionLost, match=r"no reply to 'G0 Z5' within 0.2 s"):
            drv.send("G0 Z5")
        assert time.monotonic() - t0 < 1.0


@MODES
def test_hard_limit_alarm_stops_without_unlocking(frames: Path, streaming: str) -> None:
    # ALARM:1 loses the position: the executor must not unlock ($X) and drive on by itself
    with make_emulator(faults=Faults(alarm_at_motion=5, alarm_code=1)) as emu:
        ex = _executor(emu, frames, streaming)
        ex.reset(RNG)
        moves = build_program(small_plan(), ex.profile, emu.position, axes="XYZ").motion_lines
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and "ALARM:1" in result.reason and "hard limit" in result.reason
        assert "NOT unlocked" in result.reason and "re-home ($H)" in result.reason
        assert "brush was not lifted" in result.reason and "Alarm" in result.reason
        assert "$X" not in emu.log and emu.state == "Alarm"
        assert "\x18" in emu.realtime  # the reset grblHAL demands after a critical alarm
        # nothing queued behind the alarmed move ran: X/Y where the 4th move ended
        assert moves[3].target is not None and emu.position[:2] == moves[3].target[:2]
        # the next execution is refused before anything moves, naming the alarm and the fix
        n = len(emu.log)
        again = ex.execute(small_plan(), RNG)
        assert again.aborted and "not Idle" in again.reason and "ALARM:1" in again.reason
        # the controller got the program's moves up to the alarm, unchanged and in order, and
        # nothing after (no unlock, no lift, nothing from the refused execution)
        got = emu.motion_lines()
        assert len(got) >= 5 and got == [ln.text for ln in moves[:len(got)]]
        assert not [ln for ln in emu.log[n:] if ln.startswith("G")]
        ex.close()


@MODES
def test_soft_limit_alarm_is_reset_unlocked_and_lifted(frames: Path, streaming: str) -> None:
    # the machine is smaller than the profile believes: its own soft limit must catch it
    limits = SoftLimits(lo=(0.0, 0.0, -5.0, -360.0, -90.0), hi=(110.0, 700.0, 145.0, 360.0, 90.0))
    with make_emulator(limits=limits) as emu:
        ex = _executor(emu, frames, streaming)
        ex.reset(RNG)
        result = ex.execute(small_plan(), RNG)  # x up to 100 + 30 mm = 130 > 110
        assert result.aborted and "ALARM:2" in result.reason and "soft limit" in result.reason
        assert "unlocked ($X" in result.reason and "brush lifted to Z 5" in result.reason
        beyond = [ln for ln in emu.motion_lines()
                  if any(w.startswith("X") and float(w[1:]) > 110.0 for w in ln.split())]
        assert repr(beyond[0]) in result.reason  # the line the controller refused is named
        assert all(t[0] <= 110.0 for t in emu.targets)  # no move beyond the travel was planned
        if streaming == "ack":
            assert len(beyond) == 1  # one line in flight: nothing was sent after the refused one
        else:  # lines already sent behind it were flushed with the alarm, and the reason says so
            assert len(beyond) > 1 and "queued lines after it were flushed" in result.reason
        assert emu.position[0] <= 110.0 and emu.position[2] == ex.profile.motion.pen_up_z_mm
        assert emu.log.index("$X") > emu.log.index(beyond[0])  # unlocked only after the reset
        with GrblDriver(emu.port, reply_timeout_s=1.0, connect_timeout_s=0.5) as drv:
            with pytest.raises(ControllerError, match="ALARM:2"):
                drv.send("G1 X200 F100")
            with pytest.raises(ControllerError, match="error:9"):
                drv.send("G1 X10 F100")  # locked out
            with pytest.raises(ControllerError, match="error:79"):
                drv.send("$X")  # a critical event: grblHAL wants a reset first
            assert drv.stop_motion() == 0  # reset; the machine was not moving: no ALARM:3
            drv.send("$X")
            drv.send("G1 X10 F100")
        ex.close()


@MODES
def test_estop_stops_streaming_and_lifts(frames: Path, streaming: str) -> None:
    with make_emulator(faults=Faults(reply_delay_s=0.04)) as emu:
        ex = _executor(emu, frames, streaming)
        ex.reset(RNG)
        plan = small_plan(n_strokes=3)
        n_motion = len(build_program(plan, ex.profile, emu.position, axes="XYZ").motion_lines)

        def press_estop() -> None:
            deadline = time.monotonic() + 2.0
            while len(emu.motion_lines()) < 4 and time.monotonic() < deadline:
                time.sleep(0.002)
            ex.estop()

        t = threading.Thread(target=press_estop)
        t.start()
        result = ex.execute(plan, RNG)
        t.join()
        assert result.aborted and result.reason.startswith("e-stop")
        assert "brush lifted" in result.reason
        assert "!" in emu.realtime and "\x18" in emu.realtime  # feed hold, then reset
        sent_moves = emu.motion_lines()
        assert len(sent_moves) < n_motion  # streaming stopped early
        assert sent_moves[-1] == "G53 G0 Z5.000"
        # reset only after the hold completed: position kept, no ALARM:3, no unlock needed
        assert emu.resets_in_motion == 0 and "$X" not in emu.log
        assert emu.position[2] == ex.profile.motion.pen_up_z_mm and emu.state == "Idle"
        ex.close()


def test_missing_controller_is_a_clear_error(tmp_path: Path) -> None:
    with make_emulator(banner=False, faults=Faults(silent=True)) as emu:
        with pytest.raises(HardwareError, match=f"{emu.port}: no controller answered within 0.2 s"):
            GrblDriver(emu.port, connect_timeout_s=0.2).open()
        assert emu.realtime == ["?", "?"]  # asked twice, in case the first was lost at boot
    with pytest.raises(HardwareError, match="cannot open"):
        GrblDriver(str(tmp_path / "no-such-port")).open()


def test_ctrl_c_holds_lifts_and_stops_the_run(frames: Path) -> None:
    with make_emulator(faults=Faults(reply_delay_s=0.01)) as emu:
        ex = _executor(emu, frames)
        ex.reset(RNG)
        pressed = []

        def ctrl_c_after_three_moves(direction: str, text: str) -> None:
            # Ctrl-C arrives in the main thread while it waits on the wire: deterministic here
            if direction == "rx" and len(emu.motion_lines()) >= 3 and not pressed:
                pressed.append(text)
                raise KeyboardInterrupt

        ex.driver.transcript = ctrl_c_after_three_moves
        with pytest.raises(KeyboardInterrupt):
            ex.execute(small_plan(), RNG)
        assert pressed and "!" in emu.realtime
        assert emu.log[-1] == "G53 G0 Z5.000" and "$X" not in emu.log
        assert emu.position[2] == ex.profile.motion.pen_up_z_mm
        program = build_program(small_plan(), ex.profile, emu.position, axes="XYZ")
        n_motion = len(program.motion_lines)
        assert len(emu.motion_lines()) < n_motion
        ex.close()


def test_wire_log_holds_the_program_and_every_line_exchanged(tmp_path: Path, frames: Path) -> None:
    from dataclasses import replace

    from hardware.serial_log import read_transcript

    with make_emulator(faults=Faults(alarm_at_motion=7)) as emu:
        prof = replace(profile_for(emu.port), log_dir=str(tmp_path / "wire"))
        ex = HardwareExecutor(prof, camera=FolderCamera(frames, loop=True))
        cv2.imwrite(str(frames / "f000.png"), render_sheet(ex.layout_for(small_plan())))
        ex.reset(RNG)
        result = ex.execute(small_plan(), RNG)
        assert result.aborted
        entries = read_transcript(result.info["transcript"])
        tx_lines = [e["text"] for e in entries if e.get("dir") == "tx" and len(e["text"]) > 1]
        assert tx_lines == program_log(emu)  # every line the controller received, in order
        assert any(e.get("dir") == "rx" and e["text"] == "ALARM:1" for e in entries)
        assert entries[-1]["end"]["aborted"] and "ALARM:1" in entries[-1]["end"]["reason"]
        program = (tmp_path / "wire" / "execution_001.nc").read_text()
        assert program.startswith("; robodraw plan") and "M2" in program
        ex.close()


def test_camera_failure_after_drawing_is_an_abort_with_the_brush_up(
        tmp_path: Path, emulator: ProtocolEmulator) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    ex = HardwareExecutor(profile_for(emulator.port), camera=FolderCamera(empty))
    ex.connect()
    result = ex.execute(small_plan(), RNG)
    assert result.aborted and "no picture" in result.reason and "no image files" in result.reason
    assert result.info["captured_source"] == "placeholder" and result.captured.ndim == 3
    assert result.info["lines_sent"] == result.info["lines_total"]  # the drawing itself finished
    assert emulator.position[2] == ex.profile.motion.pen_up_z_mm
    ex.close()


def test_frames_are_undistorted_with_the_profile_lens(frames: Path) -> None:
    """A calibrated lens in the profile: the executor hands rectification the pinhole picture."""
    from dataclasses import replace as dc_replace

    from robodraw_env.vision.lens import lens_from_fields

    prof = profile_for("/dev/null")
    h, w = 480, 640
    K = (600.0, 0.0, w / 2, 0.0, 600.0, h / 2, 0.0, 0.0, 1.0)
    dist = (-0.2, 0.05, 0.0, 0.0, 0.0)
    prof = dc_replace(prof, camera=dc_replace(prof.camera, camera_matrix=K, dist_coeffs=dist,
                                              calibrated_size=(w, h)))
    raw = np.full((h, w), 230, np.uint8)
    for x in range(20, w, 40):
        cv2.line(raw, (x, 0), (x, h - 1), 0, 2)
    cv2.imwrite(str(frames / "f000.png"), raw)
    ex = HardwareExecutor(prof, camera=FolderCamera(frames, loop=True))
    out, source = ex._photograph(ex.layout_for(small_plan()))
    assert source == "camera"
    expected = lens_from_fields(K, dist, (w, h)).undistort(cv2.imread(str(frames / "f000.png"), 0))
    got = out if out.ndim == 2 else cv2.cvtColor(out, cv2.COLOR_BGR2GRAY)
    assert np.array_equal(got, expected)
    assert not np.array_equal(got, raw)


def test_a_lift_that_fails_on_close_is_said_not_swallowed(emulator: ProtocolEmulator, frames: Path,
                                                          capsys) -> None:
    from dataclasses import replace

    from hardware.profile import AxisRange
    from hardware.safety import SafetyEnvelope

    ex = _executor(emulator, frames)
    ex.reset(RNG)
    assert not ex.execute(small_plan(), RNG).aborted
    prof = ex.profile
    assert prof.motion.pen_up_z_mm > 1.0
    # from here on the lift is outside what the driver may send: closing cannot lift
    tight = replace(prof.safety, z=AxisRange(-4.0, 1.0))
    ex.driver.envelope = SafetyEnvelope(tight, prof.motion.pen_down_z_mm)
    ex.close()
    assert "COULD NOT LIFT THE BRUSH on closing" in ex.close_warning
    assert "may still be down" in capsys.readouterr().err
    assert not ex.driver.is_open


def test_a_second_session_appends_to_the_wire_log_and_keeps_the_first(tmp_path: Path) -> None:
    from hardware.serial_log import SerialLog, read_transcript

    first = SerialLog(tmp_path)
    first.begin(1, "G0 Z5\nG1 X1 F100\n")
    first.record("tx", "G0 Z5")
    first.end({"aborted": True, "reason": "controller went silent"})
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    resumed = SerialLog(tmp_path)  # a resumed run: the executor counts from 1 again
    assert resumed.begin(1, "G0 Z5\n").name == "execution_002.serial.jsonl"
    resumed.end()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.name in before} == before
    assert read_transcript(tmp_path / "execution_001.serial.jsonl")[0]["text"] == "G0 Z5"


def test_a_lost_connection_says_whether_the_port_vanished_or_the_controller_went_silent(tmp_path):
    from hardware.hardware_executor import HardwareExecutor
    from tests.hardware_helpers import profile_for

    still_there = tmp_path / "ttyFAKE"
    still_there.write_text("")
    ex = HardwareExecutor(profile_for(str(still_there)))
    assert "stopped answering" in ex._lift_clause_gone() and "is gone" not in ex._lift_clause_gone()
    ex2 = HardwareExecutor(profile_for(str(tmp_path / "ttyNONE")))
    assert "is gone" in ex2._lift_clause_gone() and "BRUSH" in ex2._lift_clause_gone()
