"""Real grblHAL semantics, each through the real pty path: late M2 ok, planner fill (Bf:),
Run/Hold/Idle, WCO and WPos, a 3-axis build, ALARM:3 after a reset in motion, held errors."""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from hardware.capture import FolderCamera
from hardware.driver import GrblDriver
from hardware.emulator import Faults, ProtocolEmulator
from hardware.faults import ControllerError
from hardware.hardware_executor import HardwareExecutor
from hardware.profile import HardwareProfile
from hardware.program import build_program
from hardware.protocol import ALARMS, AXES, ERROR_CODES, parse_block, parse_status
from hardware.safety import SafetyEnvelope
from hardware.sheet import render_sheet
from tests.hardware_helpers import emulator, profile_for, program_log, small_plan

RNG = np.random.default_rng(0)


def _executor(emu: ProtocolEmulator, tmp: Path, prof: HardwareProfile | None = None) -> HardwareExecutor:
    frames = tmp / "frames"
    frames.mkdir(exist_ok=True)
    ex = HardwareExecutor(prof or profile_for(emu.port), camera=FolderCamera(frames, loop=True))
    cv2.imwrite(str(frames / "f000.png"), render_sheet(ex.layout_for(small_plan())))
    return ex


def _until(cond: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:  # type: ignore[operator]
        time.sleep(0.005)


def _settled(emu: ProtocolEmulator, quiet_s: float = 0.3, timeout: float = 5.0) -> None:
    """Wait until the emulator has read every line already on the wire (its log stops
    growing): lines the driver wrote before it saw an alarm still arrive after it, as they
    do at a real controller, which answers them with error:9."""
    deadline = time.monotonic() + timeout
    n, since = len(emu.log), time.monotonic()
    while time.monotonic() < deadline:
        time.sleep(0.01)
        if len(emu.log) != n:
            n, since = len(emu.log), time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return


def assert_inside(emu: ProtocolEmulator, prof: HardwareProfile) -> None:
    """No byte outside the envelope or the controller's axes ever reached the emulator."""
    env = SafetyEnvelope.from_profile(prof)
    for t in emu.targets:
        for a, v in zip(AXES, t):
            assert env.axis_violation(a, v) is None, (a, v)
    for line in emu.log:
        if line and not line.startswith("$"):
            words = parse_block(line).words
            assert all(a in emu.axes for a in AXES if a in words), line


def test_late_m2_ok_is_waited_for_while_the_machine_runs(tmp_path: Path) -> None:
    # the ok to M2 comes only after all queued motion: much later than reply_timeout_s
    with emulator(time_scale=0.06, planner_blocks=100) as emu:
        prof = profile_for(emu.port, reply_timeout_s=0.3)
        ex = _executor(emu, tmp_path, prof)
        ex.reset(RNG)
        result = ex.execute(small_plan(n_strokes=4), RNG)
        assert not result.aborted, result.reason
        got_m2 = next(t for t, ln in emu.received_at if ln.startswith("M2"))
        ok_m2 = next(t for t, ln in emu.sent_at if t >= got_m2 and ln == "ok")
        assert ok_m2 - got_m2 > 3 * prof.serial.reply_timeout_s  # far past the liveness limit
        assert any(ln.startswith("<Run") for ln in emu.sent)  # it was polled while running
        assert emu.state == "Idle" and emu.planned == 0 and result.info["final_state"] == "Idle"
        assert emu.position[2] == prof.motion.pen_up_z_mm
        ex.close()


def test_an_early_ok_to_m2_is_not_taken_for_the_end_of_the_motion(tmp_path: Path) -> None:
    # firmware that answers M2 at once: the last ok arrives while the machine still moves, so
    # only the status reports can tell when it is done (Idle with an empty planner)
    lines = [f"G1 X{10 + 5 * (k % 2)} Y{5 + k} F600" for k in range(12)] + ["M2"]
    with emulator(time_scale=0.05, planner_blocks=100, program_end_waits=False) as emu, \
            GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5) as drv:
        drv.stream(lines, deadline=time.monotonic() + 30)
        assert emu.state == "Run" and emu.planned > 0  # every ok is in, the motion is not done
        st = drv.wait_idle(30.0)
        assert (emu.state, emu.planned) == ("Idle", 0) and st.idle
        assert emu.position[:2] == (15.0, 16.0)

    with emulator(time_scale=0.06, planner_blocks=100, program_end_waits=False) as emu:
        ex = _executor(emu, tmp_path)
        seen: list[tuple[str, int]] = []
        capture = ex.camera.capture

        def watching() -> np.ndarray:
            seen.append((emu.state, emu.planned))
            return capture()

        ex.camera.capture = watching  # type: ignore[method-assign]
        ex.reset(RNG)
        result = ex.execute(small_plan(n_strokes=4), RNG)
        assert not result.aborted, result.reason
        got_m2 = next(t for t, ln in emu.received_at if ln.startswith("M2"))
        ok_m2 = next(t for t, ln in emu.sent_at if t >= got_m2 and ln == "ok")
        assert any(t > ok_m2 and ln.startswith("<Run") for t, ln in emu.sent_at)  # still moving
        assert seen == [("Idle", 0)]  # the picture waited for the machine
        assert (emu.state, emu.planned) == ("Idle", 0) and result.info["final_state"] == "Idle"
        assert emu.position[2] == ex.profile.motion.pen_up_z_mm
        ex.close()


def test_planner_fills_and_bf_tells_when_it_is_empty() -> None:
    lines = [f"G1 X{10 + (k % 20):d} Y{5 + k % 7:d} F3000" for k in range(60)]
    with emulator(time_scale=0.05, planner_blocks=15, rx_buffer_bytes=128) as emu, \
            GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5, mode="buffered") as drv:
        assert drv.info.build.planner_blocks == 15 and drv.info.build.rx_buffer_bytes == 128
        drv.stream(lines, deadline=time.monotonic() + 30)
        assert emu.max_planned == 15 and emu.overflows == 0  # planner full, serial never overrun
        st = drv.status()
        assert st.state == "Run" and st.planner_free is not None and st.planner_free < 15
        st = drv.wait_idle(30.0)
        assert st.idle and st.planner_free == 15 and st.mpos[:2] == (10 + 59 % 20, 5 + 59 % 7)


def test_feed_hold_is_reported_and_resumed(tmp_path: Path) -> None:
    with emulator(time_scale=0.05) as emu:
        ex = _executor(emu, tmp_path)
        ex.reset(RNG)
        seen: list[str] = []

        def on_hold(st: object) -> None:
            seen.append(st.text)  # type: ignore[attr-defined]
            threading.Timer(0.3, emu.press_cycle_start).start()  # the operator resumes

        ex.driver.on_hold = on_hold
        threading.Thread(target=lambda: (_until(lambda: emu.motion_count >= 5), emu.press_hold())).start()
        result = ex.execute(small_plan(), RNG)
        assert not result.aborted, result.reason
        assert seen and seen[0].startswith("Hold")
        assert any(ln.startswith("<Hold:0") for ln in emu.sent)  # held to a stop, then resumed
        assert emu.resets_in_motion == 0 and emu.position[2] == ex.profile.motion.pen_up_z_mm
        assert program_log(emu)[-1].startswith("M2")
        ex.close()


def test_a_hold_nobody_resumes_aborts_naming_the_hold(tmp_path: Path) -> None:
    with emulator(time_scale=0.05) as emu:
        ex = _executor(emu, tmp_path, profile_for(emu.port, hold_timeout_s=1.0))
        ex.reset(RNG)
        threading.Thread(target=lambda: (_until(lambda: emu.motion_count >= 5), emu.press_hold())).start()
        t0 = time.monotonic()
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and result.reason.startswith("hold:") and "Hold:0" in result.reason
        assert "resume it (cycle start, ~)" in result.reason and "brush lifted to Z 5" in result.reason
        assert "connection lost" not in result.reason and ex.holds  # told the operator
        assert emu.resets_in_motion == 0 and "$X" not in emu.log  # reset after a complete hold
        assert time.monotonic() - t0 < 6.0
        ex.close()


@pytest.mark.parametrize("policy", ["g53", "require_zero", "clear"])
def test_work_offsets_never_move_the_machine_outside_the_envelope(tmp_path: Path, policy: str) -> None:
    with emulator() as emu:
        emu.set_offset("G54", (300.0, -250.0, 7.0))  # would put the drawing off the bed
        prof = profile_for(emu.port, work_offsets=policy)
        ex = _executor(emu, tmp_path, prof)
        ex.reset(RNG)
        plan = small_plan()
        result = ex.execute(plan, RNG)
        assert_inside(emu, prof)
        if policy == "require_zero":
            assert result.aborted and "work offset active (G54+G92+TLO: X300 Y-250 Z7)" in result.reason
            assert emu.motion_lines() == [] and "G10 L2 P1" in result.reason
            return
        assert not result.aborted, result.reason
        expected = [t for t in (ln.target for ln in build_program(plan, prof, (0, 0, 10, 0, 0), "XYZ").motion_lines)]
        # the machine went exactly where the program says, in machine coordinates
        assert [t[:3] for t in emu.targets[-len(expected):]] == [t[:3] for t in expected]  # type: ignore[index]
        if policy == "g53":
            assert all(ln.startswith("G53 ") for ln in emu.motion_lines())
            assert emu.wco[:3] == (300.0, -250.0, 7.0)  # left alone
        else:
            assert "G92.1" in emu.log and any(ln.startswith("G10 L2 P1 X0 Y0 Z0") for ln in emu.log)
            assert emu.wco == (0.0,) * 5
        ex.close()


def test_wpos_reports_are_turned_into_machine_positions() -> None:
    # $10=0: WPos and no Bf; WCO only every few reports: the driver carries it over
    with emulator(status_mask=0) as emu:
        emu.set_offset("G54", (100.0, 50.0, -2.0, 0.0, 0.0))
        with GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5) as drv:
            drv.send("G53 G0 X120 Y80 Z10")
            for _ in range(12):  # most of these carry no WCO field
                st = drv.wait_idle(5.0)
                assert st.reported_wpos and st.mpos[:3] == (120.0, 80.0, 10.0)
                assert st.wpos[:3] == (20.0, 30.0, 12.0)
    assert parse_status("<Idle|WPos:1.000,2.000,3.000>") is not None  # no WCO yet: taken as 0


def test_three_axis_build_gets_no_a_or_b_words(tmp_path: Path) -> None:
    with emulator(axes="XYZ") as emu:
        # the 5-axis profile on a 3-axis controller: refused on connect, saying what to change
        ex5 = _executor(emu, tmp_path)
        r = ex5.execute(small_plan(), RNG)
        assert r.aborted and "reports axes XYZ" in r.reason and "serial.axes: XYZ" in r.reason
        assert emu.motion_lines() == []
        prof = profile_for(emu.port, axes="XYZ")
        ex = _executor(emu, tmp_path, prof)
        ex.reset(RNG)
        # a plan that rotates the brush: refused before anything moves
        r = ex.execute(small_plan(rotation=30.0), RNG)
        assert r.aborted and "brush rotation (A)" in r.reason and "axes XYZ" in r.reason
        assert emu.motion_lines() == []
        r = ex.execute(small_plan(), RNG)
        assert not r.aborted, r.reason
        assert emu.motion_lines() and not any("A" in ln or "B" in ln for ln in emu.log if not ln.startswith("$"))
        assert_inside(emu, prof)
        ex.close()


def test_a_words_on_a_three_axis_grblhal_are_error_36_until_cleared() -> None:
    with emulator(axes="XYZ") as emu, GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5) as drv:
        assert drv.axes == "XYZ"
        with pytest.raises(Exception, match="axis A is not on this controller"):
            drv.send("G1 X1 A0 F100")  # the driver never sends it...
        assert "G1 X1 A0 F100" not in emu.log
        drv.axes = None  # ... so bypass it to see what the firmware does
        with pytest.raises(ControllerError, match=r"error:36 .*unused value words"):
            drv.send("G1 X1 A0 F100")
        with pytest.raises(ControllerError, match="error:36"):
            drv.send("G0 Z5")  # grblHAL holds the error: a good line gets it too
        drv.send("")  # an empty line clears it
        drv.send("G0 Z5")


def test_controller_error_mid_program_is_cleared_before_the_lift(tmp_path: Path) -> None:
    # after error:N grblHAL refuses every line with the same error: the lift must still work
    with emulator(faults=Faults(error_at_motion=6, error_code=33)) as emu:
        ex = _executor(emu, tmp_path)
        ex.reset(RNG)
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and "error:33" in result.reason and "motion command target is invalid" in result.reason
        assert "brush lifted to Z 5" in result.reason and emu.position[2] == 5.0
        assert emu.state == "Idle" and "$X" not in emu.log
        again = ex.execute(small_plan(), RNG)  # the next execution starts clean
        assert not again.aborted, again.reason
        ex.close()


def test_error_22_is_held_and_the_lift_on_close_clears_it_first(tmp_path: Path) -> None:
    # the direct API: a raw G1 without F is refused before it reaches the controller; sent
    # anyway (the envelope bypassed), grblHAL answers error:22 and holds it for every later
    # G-code line, the lift included, until an empty line: close() must clear it to lift
    from hardware.faults import SafetyError

    with emulator() as emu:
        ex = _executor(emu, tmp_path)
        ex.connect()
        drv = ex.driver
        drv.send("G53 G0 X100 Y100")
        drv.send("G53 G1 Z-1 F300")  # the brush down on the paper
        drv.wait_idle(10.0)
        drv.envelope.reset_modal()  # as after a reset: no feed rate known to the check
        n = len(emu.log)
        with pytest.raises(SafetyError, match="without a feed rate"):
            drv.send("G1 X120")
        assert len(emu.log) == n  # nothing was written
        envelope, drv.envelope = drv.envelope, None
        emu.machine.modal.feed = 0.0  # a controller that never had an F word (power-up)
        with pytest.raises(ControllerError, match=r"error:22"):
            drv.send("G1 X120")
        with pytest.raises(ControllerError, match=r"error:22"):
            drv.send("G0 Z5")  # held: a good line gets the same error
        assert emu.position[2] == -1.0
        drv.envelope = envelope
        ex.close()
        assert ex.close_warning == ""
        assert emu.position[2] == ex.profile.motion.pen_up_z_mm  # lifted after all
        i = max(k for k, ln in enumerate(emu.log) if ln == "G0 Z5")
        assert emu.log[i + 1] == "" and emu.log[i + 2].startswith("G53 G0 Z")  # cleared, then lifted


def test_reset_in_motion_raises_alarm_3_and_is_not_unlocked(tmp_path: Path) -> None:
    with emulator(time_scale=0.05) as emu:
        ex = _executor(emu, tmp_path)
        ex.reset(RNG)
        threading.Thread(target=lambda: (_until(lambda: emu.motion_count >= 6 and emu.state == "Run"),
                                         emu.press_reset())).start()
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and "ALARM:3" in result.reason and "reset while in motion" in result.reason
        assert "NOT unlocked" in result.reason and "re-home the machine ($H)" in result.reason
        assert emu.state == "Alarm" and "$X" not in emu.log and emu.resets_in_motion == 1
        _settled(emu)  # lines in flight when the alarm came are the first execution's
        n_moves = len(emu.motion_lines())
        again = ex.execute(small_plan(), RNG)  # refused: the operator must re-home first
        assert again.aborted and "not Idle" in again.reason and "ALARM:3" in again.reason
        assert len(emu.motion_lines()) == n_moves
        ex.close()


def test_reconnect_drains_a_late_ok_and_waits_for_idle(tmp_path: Path) -> None:
    # a previous session left a program running: its late ok must not shift our replies
    with emulator(time_scale=0.05) as emu:
        with GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5) as old:
            old._write_raw(b"G53 G0 X300 Y300\nM2\n")  # noqa: SLF001 - a sender that just leaves
            _until(lambda: emu.state == "Run")
        ex = _executor(emu, tmp_path)
        st = ex.connect()
        assert st.idle and emu.position[:2] == (300.0, 300.0)
        assert "ok" in ex.driver.stale_replies  # the M2's ok, filed away rather than counted
        result = ex.execute(small_plan(), RNG)
        assert not result.aborted, result.reason
        assert result.info["lines_sent"] == result.info["lines_total"]
        ex.close()


def test_tables_are_complete() -> None:
    assert all(k in ERROR_CODES for k in range(1, 59)) and 79 in ERROR_CODES and 84 in ERROR_CODES
    assert sorted(ALARMS) == list(range(1, 19))
    kept = {k for k, v in ALARMS.items() if v.position_kept}
    assert 2 in kept and not {1, 3, 10, 11} & kept


def test_profile_rejects_bad_axes(tmp_path: Path) -> None:
    from robodraw_core.errors import ConfigError

    with pytest.raises(ConfigError, match="serial.axes"):
        replace(HardwareProfile(), serial=replace(HardwareProfile().serial, axes="XYQ"))


def test_the_picture_is_taken_with_the_machine_idle_and_parked(tmp_path: Path) -> None:
    with emulator(time_scale=0.05, planner_blocks=100) as emu:
        prof = profile_for(emu.port)
        prof = replace(prof, motion=replace(prof.motion, park_x_mm=750.0, park_y_mm=680.0))
        ex = _executor(emu, tmp_path, prof)
        seen: list[tuple[str, tuple[float, ...]]] = []
        cam = ex.camera
        capture = cam.capture

        def watching() -> np.ndarray:
            seen.append((emu.state, emu.position))
            return capture()

        cam.capture = watching  # type: ignore[method-assign]
        ex.reset(RNG)
        result = ex.execute(small_plan(), RNG)
        assert not result.aborted, result.reason
        assert seen == [("Idle", (750.0, 680.0, 5.0, 0.0, 0.0))] and emu.planned == 0
        ex.close()


def test_a_held_controller_is_refused_on_connect_with_what_to_do(tmp_path: Path) -> None:
    with emulator() as emu:
        ex = _executor(emu, tmp_path)
        ex.reset(RNG)
        emu.press_hold()  # Idle + feed hold: Hold:0
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and "Hold:0, not Idle" in result.reason and "cycle start (~)" in result.reason
        assert emu.motion_lines() == []
        emu.press_cycle_start()
        assert not ex.execute(small_plan(), RNG).aborted
        ex.close()


def test_held_at_open_then_resumed_still_reads_the_axes(tmp_path: Path) -> None:
    with emulator(axes="XYZ") as emu:
        emu.press_hold()
        ex = _executor(emu, tmp_path, profile_for(emu.port, axes="XYZ"))
        r = ex.execute(small_plan(), RNG)
        assert r.aborted and "Hold:0, not Idle" in r.reason and ex.driver.axes is None
        emu.press_cycle_start()
        r = ex.execute(small_plan(rotation=10.0), RNG)  # $I read now: the A plan is refused
        assert r.aborted and "brush rotation (A)" in r.reason and ex.driver.axes == "XYZ"
        assert emu.motion_lines() == []
        ex.close()


def test_inch_reports_are_refused_before_drawing(tmp_path: Path) -> None:
    with emulator(settings={13: 1}) as emu:
        ex = _executor(emu, tmp_path)
        r = ex.execute(small_plan(), RNG)
        assert r.aborted and "inches ($13=1)" in r.reason and emu.motion_lines() == []


def test_motion_past_its_time_limit_is_stopped_and_named(tmp_path: Path,
                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import hardware.program as program

    # a limit of 1 % of the motion time + 0.2 s: the machine (at 1/20 of real time) overruns it
    monkeypatch.setattr(program, "TIME_MARGIN", 0.01)
    monkeypatch.setattr(program, "TIME_SLACK_S", 0.2)
    with emulator(time_scale=0.05) as emu:
        ex = _executor(emu, tmp_path)
        ex.reset(RNG)
        result = ex.execute(small_plan(), RNG)
        assert result.aborted and result.reason.startswith("timeout:") and "time limit" in result.reason
        assert "controller still Run" in result.reason and "brush lifted to Z 5" in result.reason
        assert emu.resets_in_motion == 0  # held to a stop before the reset: position kept
        ex.close()


def test_grbl_1_1_is_three_axes_and_does_not_hold_errors() -> None:
    with emulator(flavour="grbl") as emu, GrblDriver(emu.port, reply_timeout_s=0.5, connect_timeout_s=0.5) as drv:
        assert drv.axes == "XYZ" and drv.info.build.firmware == "grbl"
        drv.axes = None
        with pytest.raises(ControllerError, match="error:20"):
            drv.send("G1 X1 A0 F100")  # grbl 1.1 has no A word at all
        drv.send("G0 Z5")  # and answers the next line on its own merits
