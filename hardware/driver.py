"""The serial driver for a grbl 1.1 / grblHAL controller: streaming, state polling, stops.

``ok`` means a line was *queued* in the controller's planner, not that it ran: a program is
finished when ``?`` reports ``Idle`` with an empty planner (:meth:`GrblDriver.wait_idle`).
While any reply is awaited the driver polls ``?`` a few times a second, so a long wait (the
``ok`` to ``M2`` arrives only after all queued motion, 20 s and more on a drawing; a full
planner delays every ``ok``) is told apart from a dead controller: the controller is lost
only when it answers neither the line nor the status query for ``reply_timeout_s``. A feed
hold (``!`` or the machine's hold button) is reported through ``on_hold`` and waited out
(resume with ``~``: :meth:`resume`), not mistaken for a lost port.

By default one line is in flight at a time (``mode="ack"``); ``mode="buffered"`` counts
characters against the controller's receive buffer. Every line is re-checked just before it
is written: against the safety envelope, and against the controller's own axes (``$I``'s
``[AXS:]``), so no word for an axis the build lacks ever reaches it. On connect the driver
drains stale input, clears grblHAL's held error state with an empty line and reads ``$I``,
``$#`` and ``$G``.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from hardware.faults import (
    ConnectionLost,
    ControllerError,
    EmergencyStop,
    HardwareError,
    SafetyError,
)
from hardware.protocol import (
    AXES,
    REALTIME_HOLD,
    REALTIME_RESET,
    REALTIME_RESUME,
    REALTIME_STATUS,
    BuildInfo,
    ProgramLine,
    Reply,
    Status,
    describe_alarm,
    parse_block,
    parse_build_info,
    parse_modes,
    parse_offsets,
    parse_reply,
    parse_settings,
    parse_status,
)
from hardware.safety import SafetyEnvelope
from robodraw_core.errors import InputError, MissingExtraError

StreamMode = Literal["ack", "buffered"]
POLL_S = 0.25
"""Status polling period while waiting (4 Hz)."""


def _serial_module() -> Any:
    try:
        import serial
    except ModuleNotFoundError:
        raise MissingExtraError("serial", "hardware") from None
    return serial


def _port_errors() -> tuple[type[BaseException], ...]:
    """What a vanished port raises: pyserial's errors, OS errors, termios errors (tcdrain)."""
    errs: list[type[BaseException]] = [_serial_module().SerialException, OSError, TypeError]
    try:
        import termios
        errs.append(termios.error)
    except ImportError:  # not POSIX
        pass
    return tuple(errs)


class ControllerHeld(HardwareError):
    """The controller stayed in a feed hold (or door state) longer than allowed."""


class MotionTimeout(HardwareError):
    """The machine was still moving past the time the program's length and feeds allow."""


@dataclass
class ControllerInfo:
    """What the controller said about itself on connect."""

    banner: str = ""
    build: BuildInfo = field(default_factory=BuildInfo)
    offsets: dict[str, tuple[float, ...]] = field(default_factory=dict)
    modes: tuple[str, ...] = ()
    status: Status | None = None

    @property
    def active_wcs(self) -> str:
        return next((m for m in self.modes if m in ("G54", "G55", "G56", "G57", "G58", "G59")), "G54")

    def work_offset(self) -> tuple[float, ...]:
        """Active coordinate system + G92 (+ TLO on Z), per axis: what WPos differs from MPos by."""
        n = len(self.build.axes)
        w = list((self.offsets.get(self.active_wcs, ()) + (0.0,) * n)[:n])
        g92 = (self.offsets.get("G92", ()) + (0.0,) * n)[:n]
        w = [a + b for a, b in zip(w, g92)]
        tlo = self.offsets.get("TLO", (0.0,))
        if n > 2 and tlo:
            w[2] += tlo[0]
        return tuple(w)


class GrblDriver:
    """One controller on one serial port."""

    def __init__(self, port: str, baud: int = 115200, *, reply_timeout_s: float = 10.0,
                 connect_timeout_s: float = 2.0, envelope: SafetyEnvelope | None = None,
                 mode: StreamMode = "ack", rx_buffer_bytes: int = 128,
                 hold_timeout_s: float = 600.0) -> None:
        if mode not in ("ack", "buffered"):
            raise ValueError(f"mode must be 'ack' or 'buffered', got {mode!r}")
        self.port = port
        self.mode: StreamMode = mode
        self.rx_buffer_bytes = rx_buffer_bytes
        self.baud = baud
        self.reply_timeout_s = reply_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.hold_timeout_s = hold_timeout_s
        self.envelope = envelope
        self.axes: str | None = None
        """The controller's axis letters (from ``$I``); lines with other axis words are refused."""
        self.transcript: Callable[[str, str], None] | None = None
        """Called with ("tx"|"rx", text) for every line and real-time byte on the wire."""
        self.on_hold: Callable[[Status], None] | None = None
        """Called once each time a wait finds the controller in Hold or Door."""
        self.messages: list[str] = []
        """Every non-acknowledgement line the controller sent (banner, [MSG:…], alarms)."""
        self.stale_replies: list[str] = []
        """Acknowledgements that arrived with no line in flight (drained on connect)."""
        self.alarms: list[int] = []
        """Every ALARM:N seen, in order."""
        self.last_status: Status | None = None
        self.info = ControllerInfo()
        self._ser: Any = None
        self._buf = bytearray()
        self._write_lock = threading.Lock()
        self._stop = threading.Event()
        self._in_flight: str | None = None
        self._last_rx = 0.0
        self._last_poll = 0.0
        self._wco: tuple[float, ...] | None = None
        self._status_waiting = 0

    # --- connection ---------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._ser is not None

    def open(self) -> None:
        """Open the port, wait for the controller, drain stale input, read ``$I``/``$#``/``$G``."""
        serial = _serial_module()
        if self._ser is not None:
            return
        try:
            self._ser = serial.Serial(self.port, self.baud, timeout=0.02, write_timeout=1.0)
        except (serial.SerialException, OSError, ValueError) as exc:
            raise HardwareError(f"serial port {self.port}: cannot open it: {exc}") from None
        self._buf.clear()
        self._stop.clear()
        self.last_status = None
        self._wco = None
        self._status_waiting = 0
        self._in_flight = None
        # a controller that resets on open prints its banner; one that does not answers '?'
        self._write_raw(REALTIME_STATUS)
        self._status_waiting = 1
        deadline = time.monotonic() + self.connect_timeout_s
        asked_again = False
        while True:
            line = self._readline(min(deadline, time.monotonic() + self.connect_timeout_s / 2))
            if line is None:
                if time.monotonic() >= deadline:
                    self.close()
                    raise HardwareError(f"serial port {self.port}: no controller answered within "
                                        f"{self.connect_timeout_s:g} s (wrong port or baud {self.baud}?)")
                if not asked_again:  # the first '?' may have been lost while it booted
                    self._write_raw(REALTIME_STATUS)
                    asked_again = True
                continue
            if self._dispatch(line) == "status" or line.lower().startswith("grbl"):
                if line.lower().startswith("grbl"):
                    self.info.banner = line
                break
        self._handshake()

    def _handshake(self) -> None:
        self.drain()
        st = self.status()
        if st.state in ("Run", "Jog", "Home"):
            # still finishing a program (e.g. a previous session's): wait, then drain its late ok
            st = self._wait_state(lambda s: s.state not in ("Run", "Jog", "Home"),
                                  self.reply_timeout_s * 6, "the controller to finish its motion")
            self.drain()
        self._command("")  # clears grblHAL's held error (clear_error); its reply proves the 1:1 sync
        if st.state in ("Idle", "Alarm"):
            self.read_build()
        else:
            self.info.modes = parse_modes(self.query("$G"))
        self.info.status = self.status()

    def read_build(self) -> ControllerInfo:
        """``$I`` (firmware, axes, planner and receive buffer sizes), ``$#`` and ``$G``; the
        controller must be Idle or in Alarm (grbl answers ``error:8`` otherwise)."""
        self.info.build = parse_build_info(self.query("$I"))
        self.axes = self.info.build.axes
        self.refresh_offsets()
        if self._wco is None and self.info.offsets:
            self._wco = self.info.work_offset()  # until a report carries WCO: itself
        return self.info

    def drain(self, quiet_s: float = 0.15, limit_s: float = 2.0) -> list[str]:
        """Read and file away everything the controller sends until it is quiet for ``quiet_s``."""
        got: list[str] = []
        end = time.monotonic() + limit_s
        while time.monotonic() < end:
            line = self._readline(time.monotonic() + quiet_s)
            if line is None:
                break
            got.append(line)
            if self._dispatch(line) == "reply":
                self.stale_replies.append(line)
        self._status_waiting = 0
        return got

    def close(self) -> None:
        if self._ser is not None:
            # a vanished port may fail to close; it is gone either way
            with contextlib.suppress(Exception):
                self._ser.close()
            self._ser = None

    def __enter__(self) -> GrblDriver:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- low level ---------------------------------------------------------------------------
    def _lost(self, exc: BaseException | str) -> ConnectionLost:
        err = ConnectionLost(self.port, self._in_flight, str(exc))
        self.close()
        return err

    def _write_raw(self, data: bytes) -> None:
        if self._ser is None:
            raise ConnectionLost(self.port, self._in_flight, "port is not open")
        if self.transcript is not None:
            self.transcript("tx", data.decode("ascii", "replace").rstrip("\n"))
        try:
            with self._write_lock:
                self._ser.write(data)
                self._ser.flush()
        except _port_errors() as exc:
            raise self._lost(exc) from None

    def _readline(self, deadline: float) -> str | None:
        """The next line from the controller, or None at ``deadline``."""
        errors = _port_errors()
        while True:
            nl = self._buf.find(b"\n")
            if nl >= 0:
                raw = bytes(self._buf[:nl])
                del self._buf[:nl + 1]
                text = raw.decode("ascii", "replace").strip()
                if text:
                    self._last_rx = time.monotonic()
                    if self.transcript is not None:
                        self.transcript("rx", text)
                    return text
                continue
            if time.monotonic() >= deadline:
                return None
            if self._ser is None:
                raise ConnectionLost(self.port, self._in_flight, "port is not open")
            try:
                chunk = self._ser.read(max(1, self._ser.in_waiting))
            except errors as exc:
                raise self._lost(exc) from None
            if chunk:
                self._buf.extend(chunk)
            elif self._stop.is_set():
                return None

    def _dispatch(self, line: str) -> str:
        """File one incoming line: "status", "reply" (ok/error/ALARM) or "message"."""
        st = parse_status(line, self._wco)
        if st is not None:
            self._status_waiting = max(0, self._status_waiting - 1)
            if st.wco is not None:
                self._wco = st.wco
            self.last_status = st
            return "status"
        reply = parse_reply(line)
        if reply is not None:
            if reply.kind == "alarm":
                self.alarms.append(reply.code)
                self.messages.append(line)
            return "reply"
        self.messages.append(line)
        return "message"

    def _poll(self) -> None:
        """Ask ``?`` if the last ask was long enough ago (a few Hz; never piles up)."""
        now = time.monotonic()
        period = min(POLL_S, self.reply_timeout_s / 4)  # several asks inside the liveness limit
        if self._status_waiting >= 2 and now - self._last_poll > 4 * period:
            self._status_waiting = 0  # a report lost on the wire must not stop the polling
        if now - self._last_poll >= period and self._status_waiting < 2:
            self._last_poll = now
            self._status_waiting += 1
            self._write_raw(REALTIME_STATUS)

    def _check_line(self, command: ProgramLine | str) -> str:
        text = command.text if isinstance(command, ProgramLine) else command.strip()
        if self.envelope is not None:
            self.envelope.check(command)
        if self.axes is not None and text and not text.startswith("$"):
            try:
                words = parse_block(text).words
            except InputError as exc:
                raise SafetyError(f"refused {text!r}: not a line the driver can verify ({exc})") from None
            missing = [a for a in AXES if a in words and a not in self.axes]
            if missing:
                raise SafetyError(f"refused {text!r}: axis {', '.join(missing)} is not on this controller "
                                  f"(it reports axes {self.axes})")
        return text

    def _await_reply(self, what: str, deadline: float | None = None,
                     allow_alarm_wait: bool = False) -> Reply:
        """The reply to the oldest line in flight, polling ``?`` meanwhile.

        Raises ConnectionLost when nothing at all (no reply, no status) arrives for
        ``reply_timeout_s``; MotionTimeout past ``deadline`` (the program's own time limit);
        ControllerHeld after ``hold_timeout_s`` in Hold; EmergencyStop after :meth:`estop`.
        """
        self._last_rx = time.monotonic()
        held_since: float | None = None
        idle_since: float | None = None
        while True:
            if self._stop.is_set():
                raise EmergencyStop(f"serial port {self.port}: e-stop while {what!r} was in flight")
            self._poll()
            line = self._readline(time.monotonic() + 0.05)
            now = time.monotonic()
            if line is not None:
                kind = self._dispatch(line)
                if kind == "reply":
                    reply = parse_reply(line)
                    assert reply is not None
                    return reply
                if kind == "status":
                    st = self.last_status
                    assert st is not None
                    if st.state in ("Hold", "Door"):
                        if held_since is None:
                            held_since = now
                            if self.on_hold is not None:
                                self.on_hold(st)
                        if deadline is not None:
                            deadline += 0.05 + POLL_S  # a hold does not use up the motion time
                        if now - held_since > self.hold_timeout_s:
                            raise ControllerHeld(
                                f"serial port {self.port}: controller in {st.text} for "
                                f"{self.hold_timeout_s:g} s while {what!r} was in flight; "
                                "resume it (cycle start, ~) or stop the run")
                    else:
                        held_since = None
                    dwell = what.upper().startswith("G4")  # Idle during a dwell is normal
                    if st.idle and not dwell and self._planner_empty(st):
                        idle_since = idle_since or now
                        if now - idle_since > self.reply_timeout_s:
                            raise self._lost(f"controller is Idle with an empty planner but never "
                                             f"answered {what!r} within {self.reply_timeout_s:g} s")
                    else:
                        idle_since = None
                continue
            if now - self._last_rx > self.reply_timeout_s:
                raise self._lost(f"no reply to {what!r} within {self.reply_timeout_s:g} s "
                                 "(and no answer to the status query '?')")
            if deadline is not None and now > deadline:
                st = self.last_status
                raise MotionTimeout(f"serial port {self.port}: {what!r} not acknowledged by its time "
                                    f"limit; controller still {st.text if st else 'silent'}")

    def _planner_empty(self, st: Status) -> bool:
        free = st.planner_free
        total = self.info.build.planner_blocks
        if free is None:
            return True
        return total is None or free >= total

    def _command(self, text: str, deadline: float | None = None) -> Reply:
        self._in_flight = text
        self._write_raw((text + "\n").encode("ascii"))
        reply = self._await_reply(text or "(empty line)", deadline)
        self._in_flight = None
        return reply

    # --- commands -----------------------------------------------------------------------------
    def send(self, command: ProgramLine | str, timeout_s: float | None = None) -> Reply:
        """Write one line (after the envelope and axes re-check) and wait for its ``ok``.

        ``timeout_s`` bounds the wait while the controller is alive but busy (a motion
        that must finish first); None: only the liveness limit applies.
        """
        text = self._check_line(command)
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        reply = self._command(text, deadline)
        if reply.kind != "ok":
            raise ControllerError(self.port, text, reply.text, self._meaning(reply))
        return reply

    @staticmethod
    def _meaning(reply: Reply) -> str:
        return reply.meaning

    def query(self, command: str, timeout_s: float = 5.0) -> list[str]:
        """A ``$`` query: the lines it printed before its ``ok``."""
        self._in_flight = command
        self._write_raw((command + "\n").encode("ascii"))
        mark = len(self.messages)
        reply = self._await_reply(command, time.monotonic() + timeout_s)
        self._in_flight = None
        if reply.kind != "ok":
            raise ControllerError(self.port, command, reply.text, self._meaning(reply))
        return self.messages[mark:]

    def refresh_offsets(self) -> ControllerInfo:
        """Re-read ``$#`` and ``$G`` (the operator may have changed offsets between drawings)."""
        self.info.offsets = parse_offsets(self.query("$#"))
        self.info.modes = parse_modes(self.query("$G"))
        return self.info

    def settings(self) -> dict[int, float]:
        return parse_settings(self.query("$$"))

    def stream(self, lines: Iterable[ProgramLine | str],
               on_ack: Callable[[int, ProgramLine | str], None] | None = None,
               deadline: float | None = None) -> int:
        """Send ``lines`` and wait for every acknowledgement; returns how many were acknowledged.

        ``mode="ack"``: one line in flight. ``mode="buffered"``: grbl's character counting.
        ``deadline`` (monotonic seconds): the program's own time limit. On an ``error``/
        ``ALARM`` reply the driver stops at once (feed hold, then soft reset), so nothing queued
        behind the bad line runs. Raises :class:`EmergencyStop`, :class:`ControllerError`,
        :class:`ControllerHeld`, :class:`MotionTimeout` or :class:`ConnectionLost`.
        """
        if self.mode == "ack":
            n = 0
            for line in lines:
                if self._stop.is_set():
                    raise EmergencyStop(f"serial port {self.port}: e-stop after {n} lines")
                text = self._check_line(line)
                reply = self._command(text, deadline)
                if reply.kind != "ok":
                    self._fail(text, reply, 0)
                n += 1
                if on_ack is not None:
                    on_ack(n, line)
            return n
        return self._stream_buffered(iter(lines), on_ack, deadline)

    def _fail(self, text: str, reply: Reply, queued: int) -> None:
        """Stop the machine at a refused line (hold, reset), then raise the controller's reply."""
        self._in_flight = None
        alarm_3 = False
        if reply.kind == "error":
            alarm_3 = self.stop_motion() == 3
        extra = f"; {queued} queued lines after it were flushed" if queued else ""
        if alarm_3:
            extra += "; stopping raised " + describe_alarm(3)
        raise ControllerError(self.port, text, reply.text, self._meaning(reply) + extra)

    def _stream_buffered(self, it: Iterator[ProgramLine | str],
                         on_ack: Callable[[int, ProgramLine | str], None] | None,
                         deadline: float | None) -> int:
        inflight: deque[tuple[ProgramLine | str, str, int]] = deque()
        used = 0
        acked = 0
        nxt: ProgramLine | str | None = next(it, None)
        while nxt is not None or inflight:
            if self._stop.is_set():
                raise EmergencyStop(f"serial port {self.port}: e-stop after {acked} lines "
                                    f"({len(inflight)} in the controller's buffer)")
            while nxt is not None:
                text = nxt.text if isinstance(nxt, ProgramLine) else nxt.strip()
                size = len(text) + 1
                if size > self.rx_buffer_bytes:
                    raise HardwareError(f"line {text!r} ({size} bytes) does not fit the controller's "
                                        f"{self.rx_buffer_bytes}-byte receive buffer")
                if inflight and used + size > self.rx_buffer_bytes:
                    break
                text = self._check_line(nxt)  # just before this line is written
                self._in_flight = inflight[0][1] if inflight else text
                self._write_raw((text + "\n").encode("ascii"))
                inflight.append((nxt, text, size))
                used += size
                nxt = next(it, None)
            line, text, size = inflight[0]
            self._in_flight = text
            reply = self._await_reply(text, deadline)
            inflight.popleft()
            used -= size
            if reply.kind != "ok":
                self._fail(text, reply, len(inflight))
            acked += 1
            if on_ack is not None:
                on_ack(acked, line)
        self._in_flight = None
        return acked

    def _wait_state(self, done: Callable[[Status], bool], timeout_s: float, what: str) -> Status:
        """Poll ``?`` until ``done(status)``; Hold is reported and does not use up the time."""
        deadline = time.monotonic() + timeout_s
        self._last_rx = time.monotonic()
        held_since: float | None = None
        while True:
            if self._stop.is_set():
                raise EmergencyStop(f"serial port {self.port}: e-stop while waiting for {what}")
            self._poll()
            line = self._readline(time.monotonic() + 0.05)
            now = time.monotonic()
            if line is None:
                if now - self._last_rx > self.reply_timeout_s:
                    raise self._lost(f"no status report within {self.reply_timeout_s:g} s while "
                                     f"waiting for {what}")
            else:
                kind = self._dispatch(line)
                if kind == "reply":
                    reply = parse_reply(line)
                    assert reply is not None
                    if reply.kind == "alarm":
                        raise ControllerError(self.port, None, reply.text, self._meaning(reply))
                    self.stale_replies.append(line)
                elif kind == "status":
                    st = self.last_status
                    assert st is not None
                    if done(st):
                        return st
                    if st.state in ("Hold", "Door"):
                        if held_since is None:
                            held_since = now
                            if self.on_hold is not None:
                                self.on_hold(st)
                        deadline += 0.05 + POLL_S
                        if now - held_since > self.hold_timeout_s:
                            raise ControllerHeld(f"serial port {self.port}: controller in {st.text} for "
                                                 f"{self.hold_timeout_s:g} s while waiting for {what}; "
                                                 "resume it (cycle start, ~) or stop the run")
                    else:
                        held_since = None
                    if st.state == "Alarm":
                        code = int(st.substate) if st.substate.isdigit() else (self.alarms[-1] if self.alarms else 0)
                        raise ControllerError(self.port, None, f"ALARM:{code}" if code else "Alarm",
                                              Reply("alarm", code).meaning if code
                                              else "controller in alarm state")
            if now > deadline:
                st = self.last_status
                raise MotionTimeout(f"serial port {self.port}: gave up waiting for {what} after "
                                    f"{timeout_s:.0f} s; controller still {st.text if st else 'silent'}")

    def wait_idle(self, timeout_s: float, what: str = "the motion to finish") -> Status:
        """Block until the controller reports Idle with an empty planner (the motion is done)."""
        return self._wait_state(lambda s: s.idle and self._planner_empty(s), timeout_s, what)

    def status(self, timeout_s: float | None = None) -> Status:
        """Ask ``?`` and return the next report (state and machine position)."""
        timeout_s = self.reply_timeout_s if timeout_s is None else timeout_s
        self._last_poll = time.monotonic()
        self._status_waiting += 1
        self._write_raw(REALTIME_STATUS)
        deadline = time.monotonic() + timeout_s
        while True:
            line = self._readline(deadline)
            if line is None:
                raise self._lost(f"no status report within {timeout_s:g} s")
            if self._dispatch(line) == "status":
                assert self.last_status is not None
                return self.last_status

    def estop(self) -> None:
        """Feed hold now (real-time ``!``) and stop streaming; safe to call from any thread."""
        self._stop.set()
        if self._ser is not None:
            with contextlib.suppress(ConnectionLost):
                self._write_raw(REALTIME_HOLD)

    def resume(self) -> None:
        """Cycle start (``~``): continue after a feed hold."""
        self._write_raw(REALTIME_RESUME)

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def stop_motion(self, hold_wait_s: float = 5.0) -> int:
        """Stop now without losing position: feed hold, wait until the hold completes
        (``Hold:0``) or the machine is Idle, then soft reset (flushes planner, receive buffer
        and grblHAL's held error). Returns the alarm the reset raised (3 when the machine was
        still moving) or 0."""
        self._stop.clear()
        self._in_flight = None
        self._write_raw(REALTIME_HOLD)
        with contextlib.suppress(MotionTimeout, ControllerError, ControllerHeld):
            self._wait_state(lambda s: s.state in ("Idle", "Alarm") or s.text == "Hold:0",
                             hold_wait_s, "the feed hold to complete")
        n_alarms = len(self.alarms)
        self._write_raw(REALTIME_RESET)
        if self.envelope is not None:
            self.envelope.reset_modal()  # the reset sets G0 and forgets the feed rate
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            line = self._readline(deadline)
            if line is None:
                break
            self._dispatch(line)
            if line.lower().startswith("grbl"):
                break
        self.drain(quiet_s=0.1)
        new = self.alarms[n_alarms:]
        return new[-1] if new else 0

    def clear_error(self) -> Reply:
        """Clear grblHAL's held error: after ``error:N`` (its default ``COMPATIBILITY_LEVEL``
        0) every G-code line is answered with the same error until an empty line, a ``$``
        command or a reset. An empty line is the way that changes no state (grbl 1.1, which
        holds no error, answers it ``ok`` too). Raises what :meth:`send` raises."""
        reply = self._command("")
        if reply.kind != "ok":
            raise ControllerError(self.port, "(empty line)", reply.text, self._meaning(reply))
        return reply

    def unlock(self) -> None:
        self.send("$X")

    def home(self, timeout_s: float = 120.0) -> None:
        self.send("$H", timeout_s)
