"""A GRBL-like motion controller on a real pseudo-terminal, for tests and dry runs.

:class:`ProtocolEmulator` opens a pty (``os.openpty``); the driver opens :attr:`port`, the
slave's path, exactly as it would open ``/dev/ttyUSB0``. A thread parses what arrives,
tracks the 5-axis position, enforces its own soft limits like a real controller (``ALARM:2``,
then ``error:9`` until ``$X``/``$H``), honours the real-time bytes (``?``, ``!``, ``~``,
0x18), keeps a log of every received line, and injects faults: vanish mid-program (the pty
closes), an alarm on the n-th motion, slow replies.
"""

from __future__ import annotations

import contextlib
import math
import os
import select
import threading
import time
import tty
from collections import deque
from dataclasses import dataclass

from hardware.protocol import (
    AXES,
    BANNER,
    REALTIME_HOLD,
    REALTIME_RESET,
    REALTIME_RESUME,
    REALTIME_STATUS,
    format_status,
    parse_block,
)
from planners.errors import InputError

Pos = tuple[float, float, float, float, float]


@dataclass(frozen=True)
class SoftLimits:
    """The emulated machine's travel (its own limits, independent of the profile's envelope)."""

    lo: Pos = (0.0, 0.0, -5.0, -360.0, -90.0)
    hi: Pos = (800.0, 700.0, 145.0, 360.0, 90.0)
    home: Pos = (0.0, 0.0, 145.0, 0.0, 0.0)


@dataclass
class _Pending:
    reply: str
    due: float
    target: Pos | None = None
    alarm_state: bool = False
    nbytes: int = 0


@dataclass
class Faults:
    """Faults to inject, by 1-based count of received motion lines."""

    vanish_at_motion: int | None = None
    """Close the pty when this motion line arrives (it gets no reply)."""
    alarm_at_motion: int | None = None
    alarm_code: int = 1
    """Reply ``ALARM:<alarm_code>`` to that motion line (1 = hard limit switch hit)."""
    reply_delay_s: float = 0.0
    """Seconds each line takes before its ``ok`` (a slow controller or a long move)."""
    silent: bool = False
    """Never answer lines or status queries (a hung controller, a wrong port)."""


class ProtocolEmulator:
    """The emulated controller. Use as a context manager, or call :meth:`start`/:meth:`stop`."""

    def __init__(self, limits: SoftLimits | None = None, *, start: Pos = (0.0, 0.0, 10.0, 0.0, 0.0),
                 faults: Faults | None = None, banner: bool = True, rx_buffer_bytes: int = 128) -> None:
        self.limits = limits or SoftLimits()
        self.faults = faults or Faults()
        self.position: Pos = tuple(float(v) for v in start)  # type: ignore[assignment]
        self.state = "Idle"
        self.log: list[str] = []
        """Every line received, in order, as sent (without the newline)."""
        self.realtime: list[str] = []
        """Every real-time byte received (``?``, ``!``, ``~``, ``\\x18``), in order."""
        self.sent: list[str] = []
        """Every line the emulator wrote back."""
        self.vanished = False
        self.rx_buffer_bytes = rx_buffer_bytes
        self.overflows = 0
        """Lines that arrived while the receive buffer was full (a real controller loses bytes)."""
        self._rx_used = 0
        self._line_bytes = 0
        self.max_unanswered = 0
        """Most lines ever received and not yet answered (1 under ok-per-line streaming)."""
        self._unanswered = 0
        self._banner = banner
        self._held = False
        self._pending: deque[_Pending] = deque()
        self._motion_count = 0
        self._modal_motion: str | None = None
        self._feed: float | None = None
        self._master = -1
        self._slave = -1
        self._running = False
        self._thread: threading.Thread | None = None
        self.port = ""

    # --- lifecycle -------------------------------------------------------------------------
    def start(self) -> ProtocolEmulator:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: bytes as a UART delivers them
        self.port = os.ttyname(self._slave)
        self._running = True
        if self._banner:
            self._write(BANNER)
        self._thread = threading.Thread(target=self._loop, name="grbl-emulator", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        self._close_fds()

    def __enter__(self) -> ProtocolEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def vanish(self) -> None:
        """Close the pty now, as when a USB cable is pulled."""
        self.vanished = True
        self._running = False
        self._close_fds()

    def _close_fds(self) -> None:
        for name in ("_master", "_slave"):
            fd = getattr(self, name)
            if fd >= 0:
                with contextlib.suppress(OSError):
                    os.close(fd)
                setattr(self, name, -1)

    # --- helpers for tests --------------------------------------------------------------------
    @property
    def motion_count(self) -> int:
        """Motion lines received so far (the fault counters count these)."""
        return self._motion_count

    def vanish_after(self, n_more: int) -> None:
        """Close the pty when the ``n_more``-th motion line from now arrives."""
        self.faults.vanish_at_motion = self._motion_count + n_more

    def motion_lines(self) -> list[str]:
        """The received lines that are G0/G1 moves."""
        out = []
        for line in self.log:
            try:
                if parse_block(line).is_motion or (self._is_modal_move(line)):
                    out.append(line)
            except InputError:
                continue
        return out

    @staticmethod
    def _is_modal_move(line: str) -> bool:
        try:
            b = parse_block(line)
        except InputError:
            return False
        return not b.codes and any(a in b.words for a in AXES)

    # --- the loop ----------------------------------------------------------------------------
    def _write(self, text: str) -> None:
        if self._master < 0:
            return
        self.sent.append(text)
        try:
            os.write(self._master, (text + "\r\n").encode("ascii"))
        except OSError:
            self._running = False

    def _loop(self) -> None:
        buf = bytearray()
        while self._running:
            now = time.monotonic()
            timeout = 0.02
            if self._pending and not self._held:
                timeout = max(0.0, min(timeout, self._pending[0].due - now))
            try:
                ready, _, _ = select.select([self._master], [], [], timeout)
            except (OSError, ValueError):
                break
            if ready:
                try:
                    data = os.read(self._master, 4096)
                except OSError:
                    data = b""
                if not data:
                    # no slave open any more (driver closed): keep serving a later open
                    time.sleep(0.01)
                for byte in data:
                    ch = bytes([byte])
                    if ch in (REALTIME_STATUS, REALTIME_HOLD, REALTIME_RESUME, REALTIME_RESET):
                        self._realtime(ch)
                    elif ch in (b"\n", b"\r"):
                        if buf:
                            self._line(buf.decode("ascii", "replace"))
                            buf.clear()
                            if not self._running:
                                return
                    else:
                        buf.extend(ch)
            self._complete_due()

    def _complete_due(self) -> None:
        now = time.monotonic()
        while self._pending and not self._held and self._pending[0].due <= now:
            p = self._pending.popleft()
            self._rx_used -= p.nbytes
            self._unanswered -= p.nbytes > 0
            if p.target is not None:
                self.position = p.target
            if p.alarm_state:
                self.state = "Alarm"
            self._write(p.reply)

    def _realtime(self, ch: bytes) -> None:
        self.realtime.append(ch.decode("ascii"))
        if ch == REALTIME_STATUS:
            if self.faults.silent:
                return
            state = self.state
            if state == "Idle" and self._pending:
                state = "Run"
            if self._held:
                state = "Hold:0"
            self._write(format_status(state, self.position))
        elif ch == REALTIME_HOLD:
            self._held = True
        elif ch == REALTIME_RESUME:
            self._held = False
        elif ch == REALTIME_RESET:
            moving = any(p.target is not None for p in self._pending)
            self._pending.clear()
            self._rx_used = 0
            self._unanswered = 0
            self._held = False
            if moving:
                self.state = "Alarm"
                self._write("ALARM:3")
            self._write(BANNER)

    def _enqueue(self, reply: str, target: Pos | None = None, alarm: bool = False) -> None:
        if self.faults.silent:
            return
        last = self._pending[-1].due if self._pending else time.monotonic()
        due = max(last, time.monotonic()) + self.faults.reply_delay_s
        if alarm:
            self.state = "Alarm"  # at parse time, as GRBL does: lines queued behind get error:9
        final = not reply.startswith("[")  # ok / error / ALARM frees the line's buffer space
        self._pending.append(_Pending(reply, due, target, alarm, self._line_bytes if final else 0))
        if final:
            self._line_bytes = 0

    def _line(self, line: str) -> None:
        nbytes = len(line) + 1
        if self._rx_used + nbytes > self.rx_buffer_bytes:
            self.overflows += 1
        self._rx_used += nbytes
        self._line_bytes = nbytes
        self._unanswered += 1
        self.max_unanswered = max(self.max_unanswered, self._unanswered)
        line = line.strip()
        self.log.append(line)
        try:
            block = parse_block(line)
        except InputError:
            self._enqueue("error:2")
            return
        if not block.text:
            self._enqueue("ok")
            return
        head = block.codes[0] if block.codes else ""
        if head.startswith("$"):
            self._system(head)
            return
        moves = block.is_motion or (not block.codes and any(a in block.words for a in AXES))
        if moves:
            self._motion_count += 1
            f = self.faults
            if f.vanish_at_motion is not None and self._motion_count >= f.vanish_at_motion:
                self.vanish()
                return
            if f.alarm_at_motion is not None and self._motion_count == f.alarm_at_motion:
                self._enqueue(f"ALARM:{f.alarm_code}", alarm=True)
                return
        if self.state == "Alarm":
            self._enqueue("error:9")
            return
        for code in block.codes:
            if code in ("G0", "G1"):
                self._modal_motion = code
            elif code in ("G21", "G90", "G94", "M2", "M30", "G4"):
                pass
            else:
                self._enqueue("error:20")
                return
        if sum(c in ("G0", "G1", "G4") for c in block.codes) > 1:
            self._enqueue("error:24")
            return
        for w in block.words:
            if w not in AXES and w not in ("F", "P"):
                self._enqueue("error:20")
                return
        if "F" in block.words:
            self._feed = block.words["F"]
        if not moves:
            self._enqueue("ok")
            return
        if self._modal_motion is None:
            self._enqueue("error:20")
            return
        if self._modal_motion == "G1" and self._feed is None:
            self._enqueue("error:22")
            return
        # target after all queued moves
        base = self.position
        for p in self._pending:
            if p.target is not None:
                base = p.target
        target = tuple(block.words.get(a, base[k]) for k, a in enumerate(AXES))
        for k, v in enumerate(target):
            if not (math.isfinite(v) and self.limits.lo[k] - 1e-9 <= v <= self.limits.hi[k] + 1e-9):
                self._enqueue("ALARM:2", alarm=True)  # soft limit: refuse, then lock out
                return
        self._enqueue("ok", target=target)  # type: ignore[arg-type]

    def _system(self, cmd: str) -> None:
        if cmd == "$X":
            self.state = "Idle"
            self._enqueue("[MSG:Caution: Unlocked]")
            self._enqueue("ok")
        elif cmd == "$H":
            self.state = "Idle"
            self._enqueue("ok", target=self.limits.home)
        elif cmd == "$$" or cmd == "$":
            self._enqueue("ok")
        else:
            self._enqueue("error:3")
