"""A grblHAL / grbl 1.1 motion controller on a real pseudo-terminal, for tests and dry runs.

:class:`ProtocolEmulator` opens a pty (``os.openpty``); the driver opens :attr:`port`, the
slave's path, exactly as it would open ``/dev/ttyUSB0``. A thread models what the firmware
does, point by point as grblHAL's core does it (``protocol.c``, ``gcode.c``, ``planner.c``):

* a serial receive buffer (bytes beyond it are lost, counted in :attr:`overflows`) and a
  **planner buffer** of ``planner_blocks`` moves: ``ok`` means *queued*; when the planner is
  full the parser stops reading and the ``ok`` waits until a block finishes;
* **motion timing**: every block takes the time of a rest-to-rest trapezoid at its feed
  (G0: the ``$110``+ max rates) and the ``$120``+ accelerations, scaled by ``time_scale``
  (1.0 = real time); ``M2``/``M30`` and ``G4`` wait for the planner to empty before their
  ``ok`` (so the ``ok`` to ``M2`` comes as late as the remaining motion);
* states ``Idle``/``Run``/``Hold:1`` (decelerating)/``Hold:0``/``Alarm``/``Home``; ``!``
  holds, ``~`` resumes, ``?`` answers ``<State|MPos:…|Bf:free,rx|FS:…|WCO:…>`` (``WPos`` when
  ``$10`` bit 0 is clear; ``WCO`` only every 10th report when idle, 30th when busy, or
  after a change, as grbl does);
* work offsets ``G54``–``G59`` (``G10 L2/L20``), ``G92``/``G92.1``, ``G53`` machine moves;
* ``$I`` (grblHAL: ``[AXS:n:XYZAB]``), ``$#``, ``$G``, ``$$``, ``$N=v``, ``$X``, ``$H``;
* a build with only some axes: a word for a missing axis is ``error:36`` on grblHAL
  (``error:20`` on grbl 1.1);
* **error persistence** (grblHAL at its default ``COMPATIBILITY_LEVEL`` 0): after an
  ``error:N`` every G-code line is answered with the same ``error:N`` until an empty line, a
  ``$`` command or a soft reset clears it;
* alarms: a soft-limit target raises ``ALARM:2``, a hard limit (injected) ``ALARM:1``; both
  are critical events ("[MSG:Reset to continue]"; ``$X``/``$H`` answer ``error:79`` and
  G-code ``error:9`` until a reset, then the machine stays locked until ``$X``/``$H``). A soft
  reset while in motion (``Run`` or ``Hold:1``) raises ``ALARM:3``; after a completed feed
  hold (``Hold:0``) it does not, and the position is kept.

Faults are injected by count of received motion lines (vanish, hard limit), or by flags.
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
from dataclasses import dataclass, field
from typing import Literal

from hardware.protocol import (
    AXES,
    CRITICAL_ALARMS,
    REALTIME_HOLD,
    REALTIME_RESET,
    REALTIME_RESUME,
    REALTIME_STATUS,
    format_status,
    parse_block,
    strip_comment,
)
from robodraw_core.errors import InputError

Pos = tuple[float, float, float, float, float]
Flavour = Literal["grblhal", "grbl"]
GRBLHAL_BANNER = "GrblHAL 1.1f ['$' or '$HELP' for help]"
GRBL_BANNER = "Grbl 1.1h ['$' for help]"
_SUPPORTED = {"G0", "G1", "G4", "G10", "G17", "G21", "G53", "G54", "G55", "G56", "G57", "G58",
              "G59", "G90", "G92", "G92.1", "G94", "M2", "M30", "M5", "M9"}
_SYNC = {"G4", "G10", "M2", "M30"}
_WCS = ("G54", "G55", "G56", "G57", "G58", "G59")


@dataclass(frozen=True)
class SoftLimits:
    """The emulated machine's travel (its own limits, independent of the profile's envelope)."""

    lo: Pos = (0.0, 0.0, -5.0, -360.0, -90.0)
    hi: Pos = (800.0, 700.0, 145.0, 360.0, 90.0)
    home: Pos = (0.0, 0.0, 145.0, 0.0, 0.0)


@dataclass
class Faults:
    """Faults to inject, by 1-based count of received motion lines."""

    vanish_at_motion: int | None = None
    """Close the pty when this motion line arrives (it gets no reply)."""
    alarm_at_motion: int | None = None
    alarm_code: int = 1
    """Raise ``ALARM:<alarm_code>`` when that motion starts to execute (1: a limit switch hit)."""
    error_at_motion: int | None = None
    error_code: int = 33
    """Answer ``error:<error_code>`` to that motion line (33: motion target invalid)."""
    reply_delay_s: float = 0.0
    """Seconds the parser spends on each line before answering (a slow controller)."""
    silent: bool = False
    """Never answer lines or status queries (a hung controller, a wrong port)."""


def default_settings(axes: str, limits: SoftLimits) -> dict[int, float]:
    """``$$`` of the emulated build (numbering as grblHAL: axis k's settings are $1x0 + k)."""
    s: dict[int, float] = {0: 10, 1: 25, 10: 3, 11: 0.010, 12: 0.002, 13: 0, 20: 1, 21: 1, 22: 1, 23: 0}
    rate = {"X": 10000.0, "Y": 10000.0, "Z": 3000.0, "A": 20000.0, "B": 20000.0}
    acc = {"X": 500.0, "Y": 500.0, "Z": 200.0, "A": 1000.0, "B": 1000.0}
    for k, a in enumerate(AXES):
        if a in axes:
            s[100 + k] = 80.0
            s[110 + k] = rate[a]
            s[120 + k] = acc[a]
            s[130 + k] = limits.hi[k] - limits.lo[k]
    return s


@dataclass
class _Block:
    target: Pos
    duration: float
    """Machine seconds (before ``time_scale``)."""
    motion_no: int = 0
    start: Pos | None = None
    elapsed: float = 0.0


@dataclass
class _Line:
    text: str
    motion_no: int = 0
    ready_at: float = 0.0
    dwell_until: float | None = None


@dataclass
class _Parser:
    """The G-code modal state grbl keeps between lines."""

    motion: str = "G0"
    feed: float = 0.0
    wcs: str = "G54"
    absolute: bool = True
    offsets: dict[str, list[float]] = field(default_factory=lambda: {w: [0.0] * 5 for w in _WCS})
    g92: list[float] = field(default_factory=lambda: [0.0] * 5)


class ProtocolEmulator:
    """The emulated controller. Use as a context manager, or call :meth:`start`/:meth:`stop`."""

    def __init__(self, limits: SoftLimits | None = None, *, start: Pos = (0.0, 0.0, 10.0, 0.0, 0.0),
                 faults: Faults | None = None, banner: bool = True, rx_buffer_bytes: int = 128,
                 axes: str | None = None, flavour: Flavour = "grblhal", planner_blocks: int = 35,
                 time_scale: float = 1.0, settings: dict[int, float] | None = None,
                 status_mask: int | None = None) -> None:
        self.limits = limits or SoftLimits()
        self.faults = faults or Faults()
        self.axes = (axes or ("XYZAB" if flavour == "grblhal" else "XYZ")).upper()  # grbl 1.1: 3 axes
        self.flavour: Flavour = flavour
        self.planner_blocks = planner_blocks
        self.time_scale = float(time_scale)
        self.settings = default_settings(self.axes, self.limits)
        if status_mask is not None:
            self.settings[10] = status_mask
        self.settings.update(settings or {})
        self.position: Pos = tuple(float(v) for v in start)  # type: ignore[assignment]
        self.state = "Idle"
        self.substate = ""
        self.alarm_code = 0
        self.critical = False
        self.log: list[str] = []
        """Every line received, in order, as sent (without the newline; empty lines as "")."""
        self.realtime: list[str] = []
        """Every real-time byte received (``?``, ``!``, ``~``, ``\\x18``), in order."""
        self.sent: list[str] = []
        """Every line the emulator wrote back."""
        self.sent_at: list[tuple[float, str]] = []
        self.received_at: list[tuple[float, str]] = []
        """(monotonic time, text) of every line written back / received."""
        self.targets: list[Pos] = []
        """Machine target of every motion the parser accepted into the planner."""
        self.vanished = False
        self.rx_buffer_bytes = rx_buffer_bytes
        self.overflows = 0
        """Bytes that arrived while the receive buffer was full (a real controller loses them)."""
        self.max_unanswered = 0
        """Most lines ever received and not yet answered (1 under ok-per-line streaming)."""
        self.max_planned = 0
        """Most blocks ever queued in the planner at once."""
        self.resets_in_motion = 0
        self._unanswered = 0
        self._banner = banner
        self._rx = bytearray()
        self._last_eol = b""
        self._planner: deque[_Block] = deque()
        self._current: _Line | None = None
        self._motion_count = 0
        self._p = _Parser()
        self._last_error = 0
        self._decel_left = 0.0
        self._reports = 0
        self._wco_dirty = True
        self._lock = threading.RLock()
        self._master = -1
        self._slave = -1
        self._running = False
        self._thread: threading.Thread | None = None
        self.port = ""

    # --- lifecycle -------------------------------------------------------------------------
    @property
    def banner_text(self) -> str:
        return GRBLHAL_BANNER if self.flavour == "grblhal" else GRBL_BANNER

    def start(self) -> ProtocolEmulator:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: bytes as a UART delivers them
        self.port = os.ttyname(self._slave)
        self._running = True
        if self._banner:
            self._write(self.banner_text)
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

    @property
    def planned(self) -> int:
        """Blocks in the planner now (the one executing included)."""
        return len(self._planner)

    @property
    def wco(self) -> Pos:
        """The work coordinate offset in effect (active G54–G59 + G92)."""
        w = self._p.offsets[self._p.wcs]
        return tuple(a + b for a, b in zip(w, self._p.g92))  # type: ignore[return-value]

    def set_offset(self, wcs: str = "G54", values: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)) -> None:
        """Set a work coordinate system's offset, as ``G10 L2`` would (a test's setup)."""
        with self._lock:
            self._p.offsets[wcs] = [float(v) for v in (tuple(values) + (0.0,) * 5)[:5]]
            self._wco_dirty = True

    def press_hold(self) -> None:
        """The operator's feed-hold button (same as ``!``)."""
        with self._lock:
            self._realtime(REALTIME_HOLD)

    def press_cycle_start(self) -> None:
        """The operator's cycle-start button (same as ``~``)."""
        with self._lock:
            self._realtime(REALTIME_RESUME)

    def press_reset(self) -> None:
        """The operator's reset button (same as 0x18): ALARM:3 if the machine is moving."""
        with self._lock:
            self._realtime(REALTIME_RESET)

    def vanish_after(self, n_more: int) -> None:
        """Close the pty when the ``n_more``-th motion line from now arrives."""
        self.faults.vanish_at_motion = self._motion_count + n_more

    def motion_lines(self) -> list[str]:
        """The received lines that are G0/G1 moves (modal moves included)."""
        out = []
        for line in self.log:
            try:
                b = parse_block(line)
            except InputError:
                continue
            if b.is_motion or (not b.codes and any(a in b.words for a in AXES)):
                out.append(line)
        return out

    # --- I/O ----------------------------------------------------------------------------------
    def _write(self, text: str) -> None:
        if self._master < 0:
            return
        if self.faults.silent:
            return
        self.sent.append(text)
        self.sent_at.append((time.monotonic(), text))
        try:
            os.write(self._master, (text + "\r\n").encode("ascii"))
        except OSError:
            self._running = False

    def _reply(self, text: str) -> None:
        """Answer the line being parsed (``ok``/``error:N``)."""
        self._unanswered = max(0, self._unanswered - 1)
        self._write(text)

    def _loop(self) -> None:
        last = time.monotonic()
        while self._running:
            busy = bool(self._planner) or self._current is not None or bool(self._rx)
            try:
                ready, _, _ = select.select([self._master], [], [], 0.002 if busy else 0.01)
            except (OSError, ValueError):
                break
            data = b""
            if ready:
                try:
                    data = os.read(self._master, 4096)
                except OSError:
                    data = b""
                if not data:
                    time.sleep(0.01)  # no slave open any more (driver closed): serve a later open
            with self._lock:
                for byte in data:
                    self._receive(bytes([byte]))
                    if not self._running:
                        return
                now = time.monotonic()
                self._advance(now - last)
                last = now
                self._parse()

    def _receive(self, ch: bytes) -> None:
        if ch in (REALTIME_STATUS, REALTIME_HOLD, REALTIME_RESUME, REALTIME_RESET):
            self._realtime(ch)
            return
        if len(self._rx) >= self.rx_buffer_bytes:
            self.overflows += 1
            return
        self._rx.extend(ch)
        if ch in (b"\n", b"\r"):
            self._unanswered += 1  # corrected in _take_line for a CR-LF pair's second half
            self.max_unanswered = max(self.max_unanswered, self._unanswered)

    # --- motion ---------------------------------------------------------------------------------
    def _block_time(self, start: Pos, target: Pos, feed: float | None) -> float:
        """Rest-to-rest trapezoid time of one move (grbl limits each axis to its rate/accel)."""
        d = [t - s for s, t in zip(start, target)]
        length = math.sqrt(sum(v * v for v in d))
        if length <= 0:
            return 0.0
        unit = [v / length for v in d]
        v_max = math.inf
        a_max = math.inf
        for k, u in enumerate(unit):
            if abs(u) > 1e-12:
                rate = self.settings.get(110 + k, 1000.0) / 60.0
                acc = self.settings.get(120 + k, 100.0)
                v_max = min(v_max, rate / abs(u))
                a_max = min(a_max, acc / abs(u))
        v = v_max if feed is None else min(v_max, feed / 60.0)
        if length >= v * v / a_max:
            return length / v + v / a_max
        return 2.0 * math.sqrt(length / a_max)

    def _planned_end(self) -> Pos:
        return self._planner[-1].target if self._planner else self.position

    def _interp(self, b: _Block) -> Pos:
        if b.start is None or b.duration <= 0:
            return self.position
        f = min(1.0, b.elapsed / b.duration)
        return tuple(s + (t - s) * f for s, t in zip(b.start, b.target))  # type: ignore[return-value]

    def _advance(self, dt: float) -> None:
        if self.state == "Hold" and self.substate == "1":
            self._decel_left -= dt
            if self._decel_left <= 0:
                self.substate = "0"
            return
        if self.state != "Run":
            return
        remaining = math.inf if self.time_scale <= 0 else dt / self.time_scale
        while remaining > 0 and self._planner:
            b = self._planner[0]
            if b.start is None:
                b.start = self.position
                f = self.faults
                if f.alarm_at_motion is not None and b.motion_no == f.alarm_at_motion:
                    self._alarm(f.alarm_code)
                    return
            need = b.duration - b.elapsed
            if remaining >= need:
                self.position = b.target
                self._planner.popleft()
                remaining -= need
            else:
                b.elapsed += remaining
                self.position = self._interp(b)
                remaining = 0.0
        if not self._planner:
            self.state = "Idle"

    def _alarm(self, code: int) -> None:
        """Raise an alarm now: motion stops, the planner is flushed."""
        self._planner.clear()
        self.state, self.substate, self.alarm_code = "Alarm", "", code
        self._write(f"ALARM:{code}")
        if code in CRITICAL_ALARMS:
            self.critical = True
            self._write("[MSG:Reset to continue]")

    # --- real-time commands ---------------------------------------------------------------------
    def _realtime(self, ch: bytes) -> None:
        self.realtime.append(ch.decode("ascii"))
        if ch == REALTIME_STATUS:
            self._write(self._status_report())
        elif ch == REALTIME_HOLD:
            if self.state == "Run":
                self.state, self.substate = "Hold", "1"
                self._decel_left = 0.05 * self.time_scale  # decelerating to a stop
                if self._planner:
                    self.position = self._interp(self._planner[0])
            elif self.state == "Idle":
                self.state, self.substate = "Hold", "0"
        elif ch == REALTIME_RESUME:
            if self.state == "Hold" and self.substate == "0":
                self.state, self.substate = ("Run" if self._planner else "Idle"), ""
        elif ch == REALTIME_RESET:
            self._reset()

    def _reset(self) -> None:
        moving = self.state in ("Run", "Home") or (self.state == "Hold" and self.substate == "1")
        if self.state == "Hold" and self._planner and self._planner[0].start is not None:
            self.position = self._interp(self._planner[0])
        self._planner.clear()
        self._rx.clear()
        self._current = None
        self._unanswered = 0
        self._last_error = 0
        self.critical = False
        keep = (self._p.offsets, self._p.g92)  # G10 offsets are in EEPROM; grblHAL keeps G92
        self._p = _Parser(offsets=keep[0], g92=keep[1])
        self.substate = ""
        if moving:
            self.resets_in_motion += 1
            self.state, self.alarm_code = "Alarm", 3
            self._write("ALARM:3")
        elif self.state != "Alarm":
            self.state = "Idle"
        self._write(self.banner_text)
        if self.state == "Alarm":
            self._write("[MSG:'$H'|'$X' to unlock]")

    def _status_report(self) -> str:
        pos = self.position
        if self._planner and self._planner[0].start is not None and self.state in ("Run", "Hold"):
            pos = self._interp(self._planner[0])
        state = f"{self.state}:{self.substate}" if self.substate else self.state
        if self.state == "Alarm" and self.alarm_code and self.flavour == "grblhal":
            state = f"Alarm:{self.alarm_code}"  # grblHAL reports the code as the substate
        mask = int(self.settings.get(10, 1))
        fields: dict[str, str] = {}
        if mask & 2:
            fields["Bf"] = f"{self.planner_blocks - len(self._planner)},{self.rx_buffer_bytes - len(self._rx)}"
        fields["FS"] = f"{self._p.feed:g},0"
        n = len(self.axes)
        refresh = 30 if self.state in ("Run", "Hold", "Home") else 10
        self._reports += 1
        if self._wco_dirty or self._reports % refresh == 0:
            fields["WCO"] = ",".join(f"{v:.3f}" for v in self.wco[:n])
            self._wco_dirty = False
        shown = pos if mask & 1 else tuple(p - o for p, o in zip(pos, self.wco))
        if self.settings.get(13, 0):  # $13=1: report in inches (linear axes only)
            shown = tuple(v / 25.4 if k < 3 else v for k, v in enumerate(shown))
        return format_status(state, shown, fields, wpos=not mask & 1, n_axes=n)

    # --- the line parser ---------------------------------------------------------------------
    def _take_line(self) -> str | None:
        while True:
            idx = [i for i in (self._rx.find(b"\n"), self._rx.find(b"\r")) if i >= 0]
            if not idx:
                return None
            i = min(idx)
            eol = bytes(self._rx[i:i + 1])
            raw = bytes(self._rx[:i]).decode("ascii", "replace")
            del self._rx[:i + 1]
            if not raw and self._last_eol and self._last_eol != eol and self.flavour == "grblhal":
                # grblHAL: the second half of a CR-LF pair is not an empty line
                self._last_eol = b""
                self._unanswered = max(0, self._unanswered - 1)
                continue
            self._last_eol = eol
            return raw

    def _parse(self) -> None:
        while self._running:
            now = time.monotonic()
            if self._current is None:
                raw = self._take_line()
                if raw is None:
                    return
                line = raw.strip()
                self.log.append(line)
                self.received_at.append((now, line))
                cur = _Line(line, ready_at=now + self.faults.reply_delay_s)
                if self._is_move(line):
                    self._motion_count += 1
                    cur.motion_no = self._motion_count
                    f = self.faults
                    if f.vanish_at_motion is not None and self._motion_count >= f.vanish_at_motion:
                        self.vanish()
                        return
                self._current = cur
            cur = self._current
            if now < cur.ready_at:
                return
            if not self._execute(cur, now):
                return  # blocked: planner full, or waiting for it to empty
            self._current = None

    def _is_move(self, line: str) -> bool:
        try:
            b = parse_block(line)
        except InputError:
            return False
        return b.is_motion or (not b.codes and any(a in b.words for a in AXES))

    def _execute(self, cur: _Line, now: float) -> bool:
        """Process the line; False while it must wait (its reply not yet written)."""
        text = strip_comment(cur.text).replace(" ", "").upper()
        if text == "":
            self._last_error = 0
            self._reply("ok")
            return True
        if text.startswith("$"):
            result = self._system(text, cur)
            if result is None:
                return False
            self._last_error = result
            self._reply("ok" if result == 0 else f"error:{result}")
            return True
        if self.state == "Alarm":
            self._last_error = 9
            self._reply("error:9")
            return True
        if self._last_error and self.flavour == "grblhal":
            self._reply(f"error:{self._last_error}")  # held until an empty line or $ or reset
            return True
        f = self.faults
        if f.error_at_motion is not None and cur.motion_no == f.error_at_motion:
            self._last_error = f.error_code if self.flavour == "grblhal" else 0
            self._reply(f"error:{f.error_code}")
            return True
        result = self._gcode(text, cur, now)
        if result is None:
            return False
        if result == -1:
            return True  # an alarm took the line (no reply)
        if self.flavour == "grblhal":
            self._last_error = result
        self._reply("ok" if result == 0 else f"error:{result}")
        return True

    def _gcode(self, text: str, cur: _Line, now: float) -> int | None:
        """0 (ok), an error code, -1 (alarm raised) or None (wait)."""
        try:
            block = parse_block(text)
        except InputError:
            return 2
        codes, words = block.codes, block.words
        for c in codes:
            if c not in _SUPPORTED:
                return 20
        for w in words:
            if w in AXES and w not in self.axes:
                return 36 if self.flavour == "grblhal" else 20
            if w not in AXES and w not in "FPL":
                return 20
        if sum(c in ("G0", "G1") for c in codes) > 1:
            return 21
        if sum(c in ("G0", "G1", "G4", "G10", "G92", "G92.1") for c in codes) > 1 and \
                any(a in words for a in AXES):
            return 24
        sync = any(c in _SYNC for c in codes)
        if sync and (self._planner or self.state not in ("Idle",)):
            return None  # protocol_buffer_synchronize(): wait for all motion to finish
        if "G4" in codes:
            if "P" not in words:
                return 28
            if cur.dwell_until is None:
                cur.dwell_until = now + words["P"] * max(self.time_scale, 0.0)
            if now < cur.dwell_until:
                return None
            return 0
        p = self._p
        for c in codes:
            if c in _WCS:
                p.wcs = c
                self._wco_dirty = True
        if "F" in words:
            if words["F"] <= 0:
                return 4
            p.feed = words["F"]
        if "G10" in codes:
            n = int(words.get("P", 1)) or _WCS.index(p.wcs) + 1
            if not 1 <= n <= 6:
                return 29
            wcs = _WCS[n - 1]
            for k, a in enumerate(AXES):
                if a in words:
                    if int(words.get("L", 2)) == 20:
                        p.offsets[wcs][k] = self.position[k] - p.g92[k] - words[a]
                    else:
                        p.offsets[wcs][k] = words[a]
            self._wco_dirty = True
            return 0
        if "G92.1" in codes:
            p.g92 = [0.0] * 5
            self._wco_dirty = True
            return 0
        if "G92" in codes:
            end = self._planned_end()
            for k, a in enumerate(AXES):
                if a in words:
                    p.g92[k] = end[k] - p.offsets[p.wcs][k] - words[a]
            self._wco_dirty = True
            return 0
        for c in codes:
            if c in ("G0", "G1"):
                p.motion = c
        if any(c in ("M2", "M30") for c in codes):
            p.motion, p.wcs, p.absolute = "G1", "G54", True  # program end resets these modes
            self._wco_dirty = True
            return 0
        if not any(a in words for a in AXES):
            return 0
        if "G53" in codes and not any(c in ("G0", "G1") for c in codes) and p.motion not in ("G0", "G1"):
            return 30
        if p.motion == "G1" and p.feed <= 0:
            return 22
        if len(self._planner) >= self.planner_blocks:
            return None  # planner full: the parser waits, and so does this line's ok
        end = self._planned_end()
        machine = "G53" in codes
        target = list(end)
        for k, a in enumerate(AXES):
            if a in words:
                off = 0.0 if machine else p.offsets[p.wcs][k] + p.g92[k]
                target[k] = words[a] + off
        tgt: Pos = tuple(target)  # type: ignore[assignment]
        if self.settings.get(20, 0):
            for k, v in enumerate(tgt):
                if AXES[k] in self.axes and not (self.limits.lo[k] - 1e-9 <= v <= self.limits.hi[k] + 1e-9):
                    # soft limit: feed hold (position kept), flush, critical alarm
                    if self._planner and self._planner[0].start is not None:
                        self.position = self._interp(self._planner[0])
                    self._unanswered = max(0, self._unanswered - 1)
                    self._alarm(2)
                    return -1
        feed = None if p.motion == "G0" else p.feed
        self._planner.append(_Block(tgt, self._block_time(end, tgt, feed), cur.motion_no))
        self.max_planned = max(self.max_planned, len(self._planner))
        self.targets.append(tgt)
        if self.state == "Idle":
            self.state = "Run"  # auto cycle start
        return 0

    def _system(self, cmd: str, cur: _Line) -> int | None:
        idle_or_alarm = self.state in ("Idle", "Alarm")
        if cmd in ("$X", "$H") and self.critical:
            return 79 if self.flavour == "grblhal" else 9
        if cmd == "$X":
            if self.state == "Alarm":
                self.state, self.alarm_code = "Idle", 0
                self._write("[MSG:Caution: Unlocked]")
            return 0
        if cmd == "$H":
            if not self.settings.get(22, 0):
                return 5
            if not idle_or_alarm:
                return 8
            self.position = self.limits.home
            self.state, self.alarm_code = "Idle", 0
            return 0
        if cmd == "$G":
            p = self._p
            self._write(f"[GC:{p.motion} {p.wcs} G17 G21 {'G90' if p.absolute else 'G91'} G94 M5 M9 T0 "
                        f"F{p.feed:g} S0]")
            return 0
        if cmd == "$$":
            if self.state in ("Run", "Hold"):
                return 8
            for k in sorted(self.settings):
                v = self.settings[k]
                self._write(f"${k}={int(v) if v == int(v) else f'{v:.3f}'}")
            return 0
        if not idle_or_alarm:
            return 8
        if cmd == "$I":
            self._write("[VER:1.1f.20231210:]" if self.flavour == "grblhal" else "[VER:1.1h.20190830:]")
            self._write(f"[OPT:V,{self.planner_blocks},{self.rx_buffer_bytes}]")
            if self.flavour == "grblhal":
                self._write(f"[AXS:{len(self.axes)}:{self.axes}]")
                self._write("[FIRMWARE:grblHAL]")
            return 0
        if cmd == "$#":
            n = len(self.axes)

            def fmt(v: list[float] | tuple[float, ...]) -> str:
                return ",".join(f"{x:.3f}" for x in list(v)[:n])

            for w in _WCS:
                self._write(f"[{w}:{fmt(self._p.offsets[w])}]")
            self._write(f"[G28:{fmt([0.0] * 5)}]")
            self._write(f"[G30:{fmt([0.0] * 5)}]")
            self._write(f"[G92:{fmt(self._p.g92)}]")
            self._write("[TLO:0.000]")
            self._write(f"[PRB:{fmt([0.0] * 5)}:0]")
            return 0
        if "=" in cmd and cmd[1:].split("=")[0].isdigit():
            key, _, val = cmd[1:].partition("=")
            try:
                self.settings[int(key)] = float(val)
            except ValueError:
                return 2
            if int(key) == 10:
                self._wco_dirty = True
            return 0
        return 3
