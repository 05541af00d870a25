"""The hardware executor: the env's Executor interface on a real robot and camera.

One :meth:`HardwareExecutor.execute` = check the whole plan against the safety envelope and
the controller's axes (nothing is sent if anything is outside), make sure the controller is
Idle with its work offsets handled as the profile says, stream the program, wait until the
controller reports Idle with an empty planner (``ok`` only means queued), and photograph the
parked sheet. A safety refusal, an e-stop, a hold that lasts too long, a controller error or
alarm, or a lost connection is returned as ``Execution(aborted=True, reason=...)`` naming the
controller's state and what the operator must do; the env truncates the episode with it.

Alarm policy (``hardware.protocol.ALARMS``): after an alarm that keeps the position (soft
limit, probe) the executor resets if needed, unlocks (``$X``) and lifts the brush; after one
that loses it (hard limit, reset in motion, e-stop, homing failures) it never unlocks by
itself: it stops and tells the operator to re-home.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hardware.capture import Camera, make_camera
from hardware.driver import ControllerHeld, GrblDriver, MotionTimeout
from hardware.faults import (
    CameraError,
    ConnectionLost,
    ControllerError,
    EmergencyStop,
    HardwareError,
    SafetyError,
)
from hardware.profile import HardwareProfile
from hardware.program import (
    MachineRates,
    Program,
    build_program,
    emitted_axes,
    lift_line,
    park_line,
)
from hardware.protocol import ALARMS, AXES, CRITICAL_ALARMS, Status, describe_alarm
from hardware.safety import SafetyEnvelope
from hardware.serial_log import SerialLog
from hardware.sheet import render_sheet
from planners.types import DrawingPlan
from robodraw_env.executor import Execution
from robodraw_env.vision.layout import SheetLayout


class _Refusal(Exception):
    """The plan or the controller is not fit to draw: nothing was sent (the message says why)."""


class HardwareExecutor:
    """Executes plans on the robot described by ``profile``.

    ``camera`` and ``driver`` default to the profile's; ``on_new_sheet(n)`` is called before
    execution ``n`` (1-based) streams, e.g. to wait for the operator to lay a fresh sheet;
    ``on_hold(status)`` when the controller is found in a feed hold (default: a line on stderr).
    """

    def __init__(self, profile: HardwareProfile, *, camera: Camera | None = None,
                 driver: GrblDriver | None = None,
                 on_new_sheet: Callable[[int], None] | None = None,
                 on_hold: Callable[[Status], None] | None = None) -> None:
        self.profile = profile
        self.close_warning = ""  # set by close() when the brush could not be lifted
        self.envelope = SafetyEnvelope.from_profile(profile)
        s = profile.serial
        self.driver = driver or GrblDriver(s.port, s.baud, reply_timeout_s=s.reply_timeout_s,
                                           connect_timeout_s=s.connect_timeout_s,
                                           envelope=self.envelope, mode=s.streaming,
                                           rx_buffer_bytes=s.rx_buffer_bytes,
                                           hold_timeout_s=s.hold_timeout_s)
        if self.driver.envelope is None:
            self.driver.envelope = self.envelope
        self.driver.on_hold = on_hold or self._announce_hold
        self._camera = camera
        self.on_new_sheet = on_new_sheet
        self.executions = 0
        self.serial_log = SerialLog(profile.log_dir) if profile.log_dir else None
        self._homed = False
        self._rates_read = False
        self.rates = MachineRates()
        self.holds: list[str] = []
        """Every hold reported to the operator (state text), in order."""

    # --- Executor ------------------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        if self._camera is None:
            self._camera = make_camera(self.profile.camera)
        return self._camera

    def _announce_hold(self, st: Status) -> None:
        self.holds.append(st.text)
        print(f"robodraw: controller on {self.driver.port} is in {st.text} (feed hold) at machine "
              f"X{st.mpos[0]:g} Y{st.mpos[1]:g} Z{st.mpos[2]:g}: press cycle start (or send ~) to "
              f"resume, Ctrl-C to abort; waiting up to {self.profile.serial.hold_timeout_s:g} s",
              file=sys.stderr, flush=True)

    def connect(self) -> Status:
        """Open the port (and home, if the profile says so) and make sure the controller can
        draw: Idle, with the profile's axes. Returns its status; raises HardwareError saying
        what the operator must do."""
        d = self.driver
        if not d.is_open:
            d.open()
            self._rates_read = False
        st = d.status()
        if st.state in ("Run", "Jog", "Home"):
            st = d.wait_idle(max(30.0, 6 * d.reply_timeout_s), "the controller to finish moving")
        if d.axes is None and st.state in ("Idle", "Alarm"):
            d.read_build()  # it was busy or held when the port was opened
        if d.axes is not None:
            have = d.info.build.axes
            missing = [a for a in self.profile.serial.axes.upper() if a not in have]
            if missing:
                d.close()
                raise HardwareError(
                    f"serial port {d.port}: the controller reports axes {have} ([AXS:] of $I) but "
                    f"the profile's serial.axes is {self.profile.serial.axes}: flash a build with "
                    f"{', '.join(missing)} or set serial.axes: {have}")
        if not self._rates_read and st.state in ("Idle", "Alarm"):
            settings: dict[int, float] = {}
            with contextlib.suppress(ControllerError):
                settings = d.settings()
                self.rates = MachineRates.from_settings(settings)
                self._rates_read = True
            if settings.get(13, 0):
                d.close()
                raise HardwareError(f"serial port {d.port}: the controller reports positions in "
                                    "inches ($13=1) but the envelope is in mm: set $13=0")
        homing = self.profile.serial.home_on_connect and not self._homed
        if homing and st.state in ("Idle", "Alarm"):
            d.home(self.profile.serial.home_timeout_s)
            self._homed = True
            st = d.status()
        if not st.idle:
            raise HardwareError(f"serial port {d.port}: controller is in {st.text}, not Idle: "
                                f"{self._state_advice(st)}")
        if d.axes is None:
            raise HardwareError(f"serial port {d.port}: the controller did not answer $I (build "
                                "info and axes): check that it runs grbl 1.1 or grblHAL")
        return st

    def _state_advice(self, st: Status) -> str:
        if st.state == "Alarm":
            last = self.driver.alarms[-1] if self.driver.alarms else 0
            code = int(st.substate) if st.substate.isdigit() else last
            info = ALARMS.get(code)
            what = (describe_alarm(code) if code
                    else "alarm (locked; the code was raised before this connection)")
            todo = (info.operator if info
                    else "home ($H), or unlock ($X) if you know the position is right")
            return f"{what}; {todo}, then start again"
        if st.state in ("Hold", "Door"):
            return ("feed hold or door: press cycle start (~) to finish the held motion, or reset, "
                    "then start again")
        if st.state == "Check":
            return "check mode ($C) is on: send $C to leave it"
        if st.state == "Sleep":
            return "the controller sleeps: reset it"
        return "wait until it is Idle"

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: connect, and open the camera now rather than find it broken
        after a drawing. The real robot has no per-episode randomness; ``rng`` is unused."""
        self.connect()
        opener = getattr(self.camera, "open", None)
        if callable(opener):
            opener()

    @property
    def twin_brush(self) -> str:
        """The profile's fitted brush twin (a YAML path), or ""."""
        return self.profile.twin_brush

    def twin_sim_config(self) -> Any:
        """The simulator's settings for this robot's twin (:func:`twin_sim_config`)."""
        return twin_sim_config(self.profile)

    def layout_for(self, plan: DrawingPlan) -> SheetLayout:
        h, w = plan.image_shape
        s = self.profile.sheet
        return SheetLayout(image_size=(w, h), px_per_mm=plan.px_per_mm, margin_mm=s.margin_mm,
                           use_crosses=s.marks in ("both", "crosses"),
                           use_aruco=s.marks in ("both", "aruco"))

    def estop(self) -> None:
        """Emergency stop from any thread: feed hold now, stop streaming, then lift."""
        self.driver.estop()

    def resume(self) -> None:
        """Cycle start (``~``) after a feed hold; safe to call from another thread."""
        self.driver.resume()

    def _offsets(self) -> None:
        """Handle work offsets as ``serial.work_offsets`` says (raises HardwareError to refuse)."""
        policy = self.profile.serial.work_offsets
        d = self.driver
        info = d.refresh_offsets()
        off = info.work_offset()
        active = {a: v for a, v in zip(AXES, off) if abs(v) > 1e-6}
        if policy == "g53" or not active:
            return
        desc = " ".join(f"{a}{v:g}" for a, v in active.items())
        if policy == "require_zero":
            raise HardwareError(
                f"serial port {d.port}: work offset active ({info.active_wcs}+G92+TLO: {desc}) but "
                "the envelope is in machine coordinates and serial.work_offsets is require_zero: "
                f"clear it (G10 L2 P{int(info.active_wcs[1:]) - 53} X0 Y0 Z0 and G92.1) or set "
                "serial.work_offsets: g53")
        n = int(info.active_wcs[1:]) - 53
        zeros = " ".join(f"{a}0" for a in info.build.axes if a in AXES)
        d.send("G92.1")
        d.send(f"G10 L2 P{n} {zeros}")
        left = {a: v for a, v in zip(AXES, d.refresh_offsets().work_offset()) if abs(v) > 1e-6}
        if left:
            raise HardwareError(f"serial port {d.port}: work offsets still active after clearing: "
                                f"{left}")

    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        """Check, stream, wait, photograph (see the module docstring); ``rng`` is unused."""
        t0 = time.perf_counter()
        layout = self.layout_for(plan)
        info: dict[str, Any] = {"backend": "hardware", "port": self.driver.port,
                                "lines_sent": 0, "lines_total": 0}
        try:
            program, limit = self._prepare(plan, info)
        except _Refusal as refusal:
            return self._refused(layout, str(refusal), info)
        self._begin(program, info)
        reason = self._stream(program, limit, info)
        return self._finish(layout, reason, info, t0)

    def _prepare(self, plan: DrawingPlan, info: dict[str, Any]) -> tuple[Program, float]:
        """Everything that must hold before a byte of the program is sent: the plan inside
        the envelope, the controller connected and Idle with its offsets handled, the
        program's own lines re-checked. Returns it and its time limit; raises _Refusal."""
        try:
            self.envelope.check_plan(plan, self.profile)
        except SafetyError as exc:
            raise _Refusal(f"safety refusal: {exc}") from exc
        try:
            st = self.connect()
            self._offsets()
            start = st.mpos
        except HardwareError as exc:
            raise _Refusal(f"not connected: {exc}") from exc
        try:
            axes = emitted_axes(plan, self.profile, self.driver.info.build.axes, start)
        except SafetyError as exc:
            raise _Refusal(f"safety refusal: {exc}") from exc
        program = build_program(plan, self.profile, start, axes)
        info["lines_total"] = len(program.lines)
        info["motion_lines_total"] = len(program.motion_lines)
        info["axes"] = axes
        limit = program.time_limit_s(self.rates)
        info["time_limit_s"] = round(limit, 1)
        try:
            self.envelope.check_program(program.lines)
        except SafetyError as exc:
            raise _Refusal(f"safety refusal: {exc}") from exc
        return program, limit

    def _begin(self, program: Program, info: dict[str, Any]) -> None:
        """Count the execution, let the operator lay a sheet, open its wire log."""
        self.executions += 1
        if self.on_new_sheet is not None:
            self.on_new_sheet(self.executions)
        if self.serial_log is not None:
            info["transcript"] = str(self.serial_log.begin(self.executions, program.text))
            self.driver.transcript = self.serial_log.record

    def _stream(self, program: Program, limit: float, info: dict[str, Any]) -> str:
        """Stream the program and wait until the controller is Idle. Returns "" when the
        drawing finished, else why it stopped, after making the machine as safe as the alarm
        policy allows. Ctrl-C is re-raised after the hold and lift."""

        def acked(n: int, _line: object) -> None:
            info["lines_sent"] = n

        try:
            deadline = time.monotonic() + limit
            self.driver.stream(program.lines, on_ack=acked, deadline=deadline)
            # the ok to M2 came after the queued motion; Idle with an empty planner confirms it
            wait = max(1.0, deadline - time.monotonic()) + 5.0
            final = self.driver.wait_idle(wait, "the drawing to finish")
            info["final_state"] = final.text
        except KeyboardInterrupt:
            self._interrupted()
            raise
        except EmergencyStop as exc:
            if self.profile.lift_after_estop:
                return f"e-stop: {exc}" + self._after_stop()
            return f"e-stop: {exc}; brush left where it stopped (lift_after_estop is false)"
        except ControllerError as exc:
            return f"controller: {exc}" + self._after_controller_error(exc)
        except ControllerHeld as exc:
            return f"hold: {exc}" + self._after_stop()
        except MotionTimeout as exc:
            return (f"timeout: {exc} (time limit {limit:.0f} s from the program's length and feeds)"
                    + self._after_stop())
        except ConnectionLost as exc:
            return f"connection lost: {exc}" + self._lift_clause_gone()
        except SafetyError as exc:  # the driver's own re-check: should never trigger
            return f"safety refusal by the driver: {exc}" + self._after_stop()
        return ""

    def _interrupted(self) -> None:
        """Ctrl-C is the operator's stop: hold, lift, then stop the whole run (not just this
        execution: an evaluation would otherwise start drawing the next episode)."""
        self.driver.estop()
        clause = self._after_stop() if self.profile.lift_after_estop else ""
        print(f"robodraw: interrupted; feed hold sent to {self.driver.port}{clause}",
              file=sys.stderr, flush=True)
        if self.serial_log is not None:
            self.serial_log.end({"aborted": True, "reason": f"interrupted (Ctrl-C){clause}"})
            self.driver.transcript = None

    def _finish(self, layout: SheetLayout, reason: str, info: dict[str, Any],
                t0: float) -> Execution:
        """Photograph the parked sheet, close the wire log, and report the execution."""
        captured, source = self._photograph(layout)
        if source != "camera":
            reason = f"{reason}; {source}" if reason else source
        if self.serial_log is not None:
            self.serial_log.end({"aborted": bool(reason), "reason": reason,
                                 "lines_sent": info["lines_sent"],
                                 "lines_total": info["lines_total"]})
            self.driver.transcript = None
        info["captured_source"] = "camera" if source == "camera" else "placeholder"
        info["seconds"] = time.perf_counter() - t0
        if self.driver.last_status is not None:
            info["last_reported_position"] = list(self.driver.last_status.mpos)
        return Execution(captured=captured, layout=layout, aborted=bool(reason), reason=reason,
                         info=info)

    def close(self) -> None:
        """Lift the brush if the machine is idle, then let go of the port and camera. A lift
        that fails is said on stderr (and kept in ``close_warning``), never swallowed."""
        self.close_warning = ""
        if self.driver.is_open:
            try:
                st = self.driver.status()
                if st.idle:
                    self.driver.clear_error()  # a line refused earlier must not refuse the lift
                    self.driver.send(lift_line(self.profile))
                    self.driver.wait_idle(30.0, "the brush to lift")
            except HardwareError as exc:
                self.close_warning = (f"COULD NOT LIFT THE BRUSH on closing ({exc}); the brush "
                                      "may still be down: check the robot")
                print(f"robodraw: {self.close_warning}", file=sys.stderr)
            self.driver.close()
        if self._camera is not None:
            self._camera.close()

    # --- internals ------------------------------------------------------------------------------
    def _refused(self, layout: SheetLayout, reason: str, info: dict[str, Any]) -> Execution:
        """Nothing moved. The camera still photographs the (untouched) sheet: the env finds
        its homography in the first picture of an episode and reuses it, so that picture
        must be a real view even when the first plan is refused."""
        captured, source = self._photograph(layout)
        if source != "camera":
            reason = f"{reason}; {source}"
        info["captured_source"] = "camera" if source == "camera" else "placeholder"
        return Execution(captured=captured, layout=layout, aborted=True, reason=reason, info=info)

    def _lift_clause_gone(self) -> str:
        """The connection is lost: say whether the device vanished (cable, USB) or is still
        there with a controller that stopped answering (crashed, reset, powered off)."""
        port = self.driver.port
        if port and os.path.exists(port):
            where = (f"the controller on serial port {port} stopped answering (the port is "
                     "still there: crashed, reset or powered off?)")
        else:
            where = f"serial port {port} is gone"
        return f"; COULD NOT LIFT THE BRUSH: {where} (the brush may still be down: check the robot)"

    def _after_stop(self) -> str:
        """Stop the machine where it is (hold, then reset), then lift when the policy allows."""
        if not self.driver.is_open:
            return self._lift_clause_gone()
        try:
            alarm = self.driver.stop_motion()
        except HardwareError as exc:
            return f"; COULD NOT STOP AND LIFT ({exc})"
        if alarm:
            return self._alarm_clause(alarm, critical_reset_done=True)
        return self._lift()

    def _after_controller_error(self, exc: ControllerError) -> str:
        if not self.driver.is_open:
            return self._lift_clause_gone()
        if not exc.is_alarm:
            return self._lift()  # the driver already stopped the machine (hold, reset)
        try:
            code = int(exc.reply.split(":", 1)[1])
        except (IndexError, ValueError):
            code = 0
        return self._alarm_clause(code, critical_reset_done=False)

    def _alarm_clause(self, code: int, critical_reset_done: bool) -> str:
        """The alarm policy: unlock and lift only where the controller kept its position."""
        d = self.driver
        info = ALARMS.get(code)
        try:
            if code in CRITICAL_ALARMS and not critical_reset_done:
                d.stop_motion()  # grblHAL accepts nothing but a reset after a critical alarm
            st = d.status()
        except HardwareError as exc:
            return f"; COULD NOT LIFT THE BRUSH ({exc})"
        if info is not None and info.position_kept:
            try:
                if st.state == "Alarm":
                    d.unlock()
            except HardwareError as exc:
                return f"; could not unlock after {describe_alarm(code)} ({exc}); {info.operator}"
            return f"; unlocked ($X: {describe_alarm(code)} keeps the position)" + self._lift()
        todo = info.operator if info else "check the machine, then home ($H)"
        return (f"; controller left in {st.text} after {describe_alarm(code)}, NOT unlocked: "
                f"{todo}; "
                f"the brush was not lifted (last reported Z {st.mpos[2]:g}, it may still be down)")

    def _lift(self) -> str:
        """Raise the brush (and park) and wait until the controller reports it done."""
        d = self.driver
        if not d.is_open:
            return self._lift_clause_gone()
        try:
            d.clear_error()  # a held error:N would refuse the lift too
            d.send(lift_line(self.profile))
            st = d.wait_idle(30.0, "the brush to lift")
            clause = f"; brush lifted to Z {st.mpos[2]:g} ({st.text})"
            park = park_line(self.profile)
            if park is not None:
                d.send(park)
                st = d.wait_idle(60.0, "the park move")
                clause += f" and parked at X{st.mpos[0]:g} Y{st.mpos[1]:g}"
            return clause
        except HardwareError as exc:
            return f"; COULD NOT LIFT THE BRUSH ({exc})"

    def _photograph(self, layout: SheetLayout) -> tuple[np.ndarray, str]:
        if self.profile.camera.settle_s > 0:
            time.sleep(self.profile.camera.settle_s)
        try:
            frame = np.asarray(self.camera.capture())
        except CameraError as exc:
            return render_sheet(layout), f"no picture: {exc}"
        cam = self.profile.camera
        if cam.camera_matrix:  # a calibrated lens: rectification sees the pinhole picture
            from robodraw_env.vision.lens import lens_from_fields

            lens = lens_from_fields(cam.camera_matrix, cam.dist_coeffs, cam.calibrated_size)
            if lens is not None:
                frame = lens.undistort(frame)
        return frame, "camera"


def twin_sim_config(profile: HardwareProfile) -> Any:
    """The simulator's settings for a robot's brush twin: the brush moves at the robot's
    drawing feed, on a sheet with the robot's margins and marks."""
    from dataclasses import replace

    from robodraw_env.sim.config import SimConfig

    base = SimConfig()
    m, s = profile.motion, profile.sheet
    return replace(base, brush=replace(base.brush, feed_mm_s=m.draw_feed_mm_min / 60.0),
                   paper=replace(base.paper, margin_mm=s.margin_mm, marks=s.marks))
