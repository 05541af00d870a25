"""The hardware executor: the env's Executor interface on a real robot and camera.

One :meth:`HardwareExecutor.execute` = check the whole plan against the safety envelope
(nothing is sent if any point is outside), stream it with ok-acknowledgement, lift the
brush, park, photograph the sheet. A safety refusal, an e-stop, a controller alarm or a
lost connection is returned as ``Execution(aborted=True, reason=...)`` — the env truncates
the episode with that reason — and the brush is lifted whenever the controller still listens.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from hardware.camera import Camera, make_camera
from hardware.driver import GrblDriver
from hardware.errors import (
    CameraError,
    ConnectionLost,
    ControllerError,
    EmergencyStop,
    HardwareError,
    SafetyError,
)
from hardware.profile import HardwareProfile
from hardware.program import build_program, lift_line, park_line
from hardware.runlog import SerialLog
from hardware.safety import SafetyEnvelope
from hardware.sheet import render_sheet
from planners.types import DrawingPlan
from robodraw_env.executor import Execution
from robodraw_env.vision.layout import SheetLayout


class HardwareExecutor:
    """Executes plans on the robot described by ``profile``.

    ``camera`` and ``driver`` default to the profile's; ``on_new_sheet(n)`` is called before
    execution ``n`` (1-based) streams, e.g. to wait for the operator to lay a fresh sheet.
    """

    def __init__(self, profile: HardwareProfile, *, camera: Camera | None = None,
                 driver: GrblDriver | None = None,
                 on_new_sheet: Callable[[int], None] | None = None) -> None:
        self.profile = profile
        self.envelope = SafetyEnvelope.from_profile(profile)
        s = profile.serial
        self.driver = driver or GrblDriver(s.port, s.baud, reply_timeout_s=s.reply_timeout_s,
                                           connect_timeout_s=s.connect_timeout_s,
                                           envelope=self.envelope, mode=s.streaming,
                                           rx_buffer_bytes=s.rx_buffer_bytes)
        if self.driver.envelope is None:
            self.driver.envelope = self.envelope
        self._camera = camera
        self.on_new_sheet = on_new_sheet
        self.executions = 0
        self.serial_log = SerialLog(profile.log_dir) if profile.log_dir else None
        self._homed = False

    # --- Executor ------------------------------------------------------------------------------
    @property
    def camera(self) -> Camera:
        if self._camera is None:
            self._camera = make_camera(self.profile.camera)
        return self._camera

    def connect(self) -> None:
        """Open the port (and home, if the profile says so); raises HardwareError."""
        if not self.driver.is_open:
            self.driver.open()
            if self.profile.serial.home_on_connect and not self._homed:
                self.driver.home(self.profile.serial.home_timeout_s)
                self._homed = True
        st = self.driver.status()
        if st.state.startswith("Alarm"):
            raise HardwareError(f"serial port {self.driver.port}: controller is in alarm; "
                                "clear it (home with $H or unlock with $X) before drawing")

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: connect, and open the camera now rather than find it broken
        after a drawing. The real robot has no per-episode randomness; ``rng`` is unused."""
        self.connect()
        opener = getattr(self.camera, "open", None)
        if callable(opener):
            opener()

    def layout_for(self, plan: DrawingPlan) -> SheetLayout:
        h, w = plan.image_shape
        s = self.profile.sheet
        return SheetLayout(image_size=(w, h), px_per_mm=plan.px_per_mm, margin_mm=s.margin_mm,
                           use_crosses=s.marks in ("both", "crosses"),
                           use_aruco=s.marks in ("both", "aruco"))

    def estop(self) -> None:
        """Emergency stop from any thread: feed hold now, stop streaming, then lift."""
        self.driver.estop()

    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        t0 = time.perf_counter()
        layout = self.layout_for(plan)
        info: dict[str, Any] = {"backend": "hardware", "port": self.driver.port,
                                "lines_sent": 0, "lines_total": 0}
        try:
            self.envelope.check_plan(plan, self.profile)
        except SafetyError as exc:
            return self._refused(layout, f"safety refusal: {exc}", info)
        try:
            self.connect()
            start = self.driver.status().mpos
        except HardwareError as exc:
            return self._refused(layout, f"not connected: {exc}", info)
        program = build_program(plan, self.profile, start)
        info["lines_total"] = len(program.lines)
        info["motion_lines_total"] = len(program.motion_lines)
        try:
            self.envelope.check_program(program.lines)
        except SafetyError as exc:
            return self._refused(layout, f"safety refusal: {exc}", info)
        self.executions += 1
        if self.on_new_sheet is not None:
            self.on_new_sheet(self.executions)
        if self.serial_log is not None:
            info["transcript"] = str(self.serial_log.begin(self.executions, program.text))
            self.driver.transcript = self.serial_log.record

        reason = ""

        def acked(n: int, _line: object) -> None:
            info["lines_sent"] = n

        try:
            self.driver.stream(program.lines, on_ack=acked)
        except KeyboardInterrupt:
            # Ctrl-C is the operator's stop: hold, lift, then stop the whole run (not just
            # this execution: an evaluation would otherwise start drawing the next episode)
            self.driver.estop()
            clause = self._lift(recover=True) if self.profile.lift_after_estop else ""
            print(f"robodraw: interrupted; feed hold sent to {self.driver.port}{clause}",
                  file=sys.stderr, flush=True)
            if self.serial_log is not None:
                self.serial_log.end({"aborted": True, "reason": f"interrupted (Ctrl-C){clause}"})
                self.driver.transcript = None
            raise
        except EmergencyStop as exc:
            reason = f"e-stop: {exc}"
            if self.profile.lift_after_estop:
                reason += self._lift(recover=True)
            else:
                reason += "; brush left where it stopped (lift_after_estop is false)"
        except ControllerError as exc:
            reason = f"controller: {exc}"
            reason += self._lift(recover=exc.is_alarm or self.driver.needs_unlock)
        except ConnectionLost as exc:
            reason = f"connection lost: {exc}"
            reason += self._lift(recover=False)
        except SafetyError as exc:  # the driver's own re-check: should never trigger
            reason = f"safety refusal by the driver: {exc}"
            reason += self._lift(recover=False)
        else:
            try:
                self.driver.status()
            except HardwareError as exc:
                reason = f"connection lost after the program: {exc}"
        captured, source = self._photograph(layout)
        if source != "camera":
            reason = f"{reason}; {source}" if reason else source
        if self.serial_log is not None:
            self.serial_log.end({"aborted": bool(reason), "reason": reason,
                                 "lines_sent": info["lines_sent"], "lines_total": info["lines_total"]})
            self.driver.transcript = None
        info["captured_source"] = "camera" if source == "camera" else "placeholder"
        info["seconds"] = time.perf_counter() - t0
        if self.driver.last_status is not None:
            info["last_reported_position"] = list(self.driver.last_status.mpos)
        return Execution(captured=captured, layout=layout, aborted=bool(reason), reason=reason, info=info)

    def close(self) -> None:
        if self.driver.is_open:
            with contextlib.suppress(HardwareError):
                self.driver.send(lift_line(self.profile))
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

    def _lift(self, recover: bool) -> str:
        """Raise the brush if the controller still listens; a clause for the reason."""
        if not self.driver.is_open:
            return (f"; COULD NOT LIFT THE BRUSH: serial port {self.driver.port} is gone "
                    "(the brush may still be down: check the robot)")
        try:
            if recover:
                self.driver.recover()
            self.driver.send(lift_line(self.profile))
            st = self.driver.status()
            clause = f"; brush lifted to Z {st.mpos[2]:g}"
            if park_line(self.profile) is not None:
                self.driver.send(park_line(self.profile))  # type: ignore[arg-type]
                clause += " and parked"
            return clause
        except HardwareError as exc:
            return f"; COULD NOT LIFT THE BRUSH ({exc})"

    def _photograph(self, layout: SheetLayout) -> tuple[np.ndarray, str]:
        if self.profile.camera.settle_s > 0:
            time.sleep(self.profile.camera.settle_s)
        try:
            return np.asarray(self.camera.capture()), "camera"
        except CameraError as exc:
            return render_sheet(layout), f"no picture: {exc}"
