"""The serial driver for a GRBL-like controller: ok-acknowledged streaming, e-stop, timeouts.

By default one line is in flight at a time: the next is written only after the controller
answered ``ok`` to the previous, so an ``error``/``ALARM`` stops the program at the line that
caused it and nothing queued behind it moves the robot. ``mode="buffered"`` counts characters
against the controller's receive buffer instead (smoother motion on dense polylines) and
flushes the controller with a reset on any error. Every motion line is re-checked against
the safety envelope just before it is written. A port that vanishes (cable pulled, device
gone) raises :class:`ConnectionLost` naming the port and the line in flight.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Literal

from hardware.errors import ConnectionLost, ControllerError, EmergencyStop, HardwareError
from hardware.protocol import (
    BANNER,
    REALTIME_HOLD,
    REALTIME_RESET,
    REALTIME_STATUS,
    ProgramLine,
    Reply,
    Status,
    parse_reply,
    parse_status,
)
from hardware.safety import SafetyEnvelope
from planners.errors import MissingExtraError

StreamMode = Literal["ack", "buffered"]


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


class GrblDriver:
    """One controller on one serial port."""

    def __init__(self, port: str, baud: int = 115200, *, reply_timeout_s: float = 10.0,
                 connect_timeout_s: float = 2.0, envelope: SafetyEnvelope | None = None,
                 mode: StreamMode = "ack", rx_buffer_bytes: int = 128) -> None:
        if mode not in ("ack", "buffered"):
            raise ValueError(f"mode must be 'ack' or 'buffered', got {mode!r}")
        self.port = port
        self.mode: StreamMode = mode
        self.rx_buffer_bytes = rx_buffer_bytes
        self.needs_unlock = False
        self.baud = baud
        self.reply_timeout_s = reply_timeout_s
        self.connect_timeout_s = connect_timeout_s
        self.envelope = envelope
        self.transcript: Callable[[str, str], None] | None = None
        """Called with ("tx"|"rx", text) for every line and real-time byte on the wire."""
        self.messages: list[str] = []
        """Every non-acknowledgement line the controller sent (banner, [MSG:…], alarms)."""
        self.last_status: Status | None = None
        self._ser: Any = None
        self._buf = bytearray()
        self._write_lock = threading.Lock()
        self._stop = threading.Event()
        self._in_flight: str | None = None

    # --- connection ---------------------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._ser is not None

    def open(self) -> None:
        """Open the port and wait for the controller (its banner, or an answer to ``?``)."""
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
        # a controller that resets on open prints its banner; one that does not answers '?'
        self._write_raw(REALTIME_STATUS)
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
            st = parse_status(line)
            if st is not None:
                self.last_status = st
                return
            if line.startswith("Grbl"):
                return
            self.messages.append(line)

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

    def _await_reply(self, what: str, timeout_s: float) -> Reply:
        deadline = time.monotonic() + timeout_s
        while True:
            if self._stop.is_set():
                raise EmergencyStop(f"serial port {self.port}: e-stop while {what!r} was in flight")
            line = self._readline(min(deadline, time.monotonic() + 0.05))
            if line is None:
                if self._stop.is_set():
                    continue
                if time.monotonic() >= deadline:
                    raise self._lost(f"no reply to {what!r} within {timeout_s:g} s")
                continue
            reply = parse_reply(line)
            if reply is not None:
                return reply
            st = parse_status(line)
            if st is not None:
                self.last_status = st
            else:
                self.messages.append(line)

    # --- commands -----------------------------------------------------------------------------
    def send(self, command: ProgramLine | str, timeout_s: float | None = None) -> Reply:
        """Write one line (after the envelope re-check) and wait for its acknowledgement."""
        text = command.text if isinstance(command, ProgramLine) else command.strip()
        if self.envelope is not None:
            self.envelope.check(command)
        self._in_flight = text
        self._write_raw((text + "\n").encode("ascii"))
        reply = self._await_reply(text, self.reply_timeout_s if timeout_s is None else timeout_s)
        self._in_flight = None
        if reply.kind != "ok":
            raise ControllerError(self.port, text, reply.text, reply.meaning)
        return reply

    def stream(self, lines: Iterable[ProgramLine | str],
               on_ack: Callable[[int, ProgramLine | str], None] | None = None) -> int:
        """Send ``lines`` and wait for every acknowledgement; returns how many were acknowledged.

        ``mode="ack"``: one line in flight, the next written after the previous ``ok``.
        ``mode="buffered"``: GRBL's character counting — lines are written while their bytes
        fit the controller's receive buffer (``rx_buffer_bytes``), so its planner sees the
        next segments and does not stop at every polyline vertex; on any ``error``/``ALARM``
        the driver holds and soft-resets at once, so nothing queued behind the bad line runs.

        Raises :class:`EmergencyStop` (after :meth:`estop`), :class:`ControllerError` or
        :class:`ConnectionLost` at the oldest unacknowledged line.
        """
        if self.mode == "ack":
            n = 0
            for line in lines:
                if self._stop.is_set():
                    raise EmergencyStop(f"serial port {self.port}: e-stop after {n} lines")
                self.send(line)
                n += 1
                if on_ack is not None:
                    on_ack(n, line)
            return n
        return self._stream_buffered(iter(lines), on_ack)

    def _stream_buffered(self, it: Iterator[ProgramLine | str],
                         on_ack: Callable[[int, ProgramLine | str], None] | None) -> int:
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
                if self.envelope is not None:
                    self.envelope.check(nxt)  # just before this line is written
                self._in_flight = inflight[0][1] if inflight else text
                self._write_raw((text + "\n").encode("ascii"))
                inflight.append((nxt, text, size))
                used += size
                nxt = next(it, None)
            line, text, size = inflight[0]
            self._in_flight = text
            reply = self._await_reply(text, self.reply_timeout_s)
            inflight.popleft()
            used -= size
            if reply.kind != "ok":
                queued = len(inflight)
                self._flush_controller()
                self._in_flight = None
                extra = f"; {queued} queued lines after it were flushed by a reset" if queued else ""
                raise ControllerError(self.port, text, reply.text, reply.meaning + extra)
            acked += 1
            if on_ack is not None:
                on_ack(acked, line)
        self._in_flight = None
        return acked

    def _flush_controller(self) -> None:
        """Hold and soft-reset: drop whatever the controller still has queued."""
        self._write_raw(REALTIME_HOLD)
        self._write_raw(REALTIME_RESET)
        self.needs_unlock = True

    def status(self, timeout_s: float = 1.0) -> Status:
        """Ask ``?`` and return the report (state and machine position)."""
        self._write_raw(REALTIME_STATUS)
        deadline = time.monotonic() + timeout_s
        while True:
            line = self._readline(deadline)
            if line is None:
                raise self._lost(f"no status report within {timeout_s:g} s")
            st = parse_status(line)
            if st is not None:
                self.last_status = st
                return st
            if parse_reply(line) is None:
                self.messages.append(line)

    def estop(self) -> None:
        """Feed hold now (real-time ``!``) and stop streaming; safe to call from any thread."""
        self._stop.set()
        if self._ser is not None:
            with contextlib.suppress(ConnectionLost):
                self._write_raw(REALTIME_HOLD)

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def recover(self, timeout_s: float = 2.0) -> None:
        """After an e-stop or alarm: soft reset (flushes the controller's queue), unlock."""
        self._stop.clear()
        self._in_flight = None
        self._write_raw(REALTIME_RESET)
        deadline = time.monotonic() + timeout_s
        while True:
            line = self._readline(deadline)
            if line is None:
                break
            if line.startswith("Grbl") or line == BANNER:
                break
            self.messages.append(line)
        self.send("$X", timeout_s)
        self.needs_unlock = False

    def home(self, timeout_s: float = 120.0) -> None:
        self.send("$H", timeout_s)
