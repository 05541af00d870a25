"""The emulated controller: wire, planner, G-code, ``$`` commands and reports put together.

:class:`ProtocolEmulator` owns the thread that plays the firmware's main loop (read bytes,
run real-time commands, advance motion, parse lines), the real-time commands (``?``, ``!``,
``~``, soft reset), the alarms, and the rules for what each line is answered and when
(error persistence, alarm lock-out, injected faults). The parts it composes keep no
reference to it.
"""

from __future__ import annotations

import math
import threading
import time

from hardware.emulator.gcode import SOFT_LIMIT, GcodeInterpreter, Line, is_move
from hardware.emulator.machine import Build, Faults, Flavour, Pos, SoftLimits, default_settings
from hardware.emulator.planner import Planner
from hardware.emulator.report import StatusReporter
from hardware.emulator.state import MachineState
from hardware.emulator.system import SystemCommands
from hardware.emulator.transport import PtyTransport, RxBuffer
from hardware.protocol import (
    CRITICAL_ALARMS,
    REALTIME_HOLD,
    REALTIME_RESET,
    REALTIME_RESUME,
    REALTIME_STATUS,
    strip_comment,
)


class ProtocolEmulator:
    """The emulated controller. Use as a context manager, or call :meth:`start`/:meth:`stop`."""

    def __init__(self, limits: SoftLimits | None = None, *,
                 start: Pos = (0.0, 0.0, 10.0, 0.0, 0.0), faults: Faults | None = None,
                 banner: bool = True, rx_buffer_bytes: int = 128, axes: str | None = None,
                 flavour: Flavour = "grblhal", planner_blocks: int = 35, time_scale: float = 1.0,
                 settings: dict[int, float] | None = None, status_mask: int | None = None,
                 program_end_waits: bool = True) -> None:
        limits = limits or SoftLimits()
        axes = (axes or ("XYZAB" if flavour == "grblhal" else "XYZ")).upper()  # grbl 1.1: 3 axes
        self.build = Build(axes, flavour, limits, float(time_scale), program_end_waits)
        self.faults = faults or Faults()
        values = default_settings(axes, limits)
        if status_mask is not None:
            values[10] = status_mask
        values.update(settings or {})
        position: Pos = tuple(float(v) for v in start)  # type: ignore[assignment]
        self.machine = MachineState(position, values)
        self.planner = Planner(planner_blocks)
        self.rx = RxBuffer(rx_buffer_bytes, flavour)
        self.wire = PtyTransport()
        self.gcode = GcodeInterpreter(self.build, self.machine, self.planner)
        self.system = SystemCommands(self.build, self.machine, self.planner, self.rx, self._write)
        self.reporter = StatusReporter(self.build, self.machine, self.planner, self.rx)
        self.log: list[str] = []
        """Every line received, in order, as sent (without the newline; empty lines as "")."""
        self.realtime: list[str] = []
        """Every real-time byte received (``?``, ``!``, ``~``, ``\\x18``), in order."""
        self.sent: list[str] = []
        """Every line the emulator wrote back."""
        self.sent_at: list[tuple[float, str]] = []
        self.received_at: list[tuple[float, str]] = []
        """(monotonic time, text) of every line written back / received."""
        self.vanished = False
        self.crashed = False
        self.resets_in_motion = 0
        self._banner = banner
        self._current: Line | None = None
        self._motion_count = 0
        self._last_error = 0
        self._decel_left = 0.0
        self._lock = threading.RLock()
        self._running = False
        self._thread: threading.Thread | None = None

    # --- the build and the machine, as attributes ------------------------------------------------
    @property
    def limits(self) -> SoftLimits:
        return self.build.limits

    @property
    def axes(self) -> str:
        return self.build.axes

    @property
    def flavour(self) -> Flavour:
        return self.build.flavour

    @property
    def time_scale(self) -> float:
        return self.build.time_scale

    @time_scale.setter
    def time_scale(self, value: float) -> None:
        self.build.time_scale = float(value)

    @property
    def settings(self) -> dict[int, float]:
        return self.machine.settings

    @property
    def position(self) -> Pos:
        return self.machine.position

    @position.setter
    def position(self, value: Pos) -> None:
        self.machine.position = value

    @property
    def state(self) -> str:
        return self.machine.state

    @property
    def substate(self) -> str:
        return self.machine.substate

    @property
    def alarm_code(self) -> int:
        return self.machine.alarm_code

    @property
    def critical(self) -> bool:
        return self.machine.critical

    @property
    def planner_blocks(self) -> int:
        return self.planner.capacity

    @property
    def rx_buffer_bytes(self) -> int:
        return self.rx.capacity

    @property
    def targets(self) -> list[Pos]:
        """Machine target of every motion the parser accepted into the planner."""
        return self.gcode.targets

    @property
    def overflows(self) -> int:
        """Bytes that arrived while the receive buffer was full (a real controller loses them)."""
        return self.rx.overflows

    @property
    def max_unanswered(self) -> int:
        """Most lines ever received and not yet answered (1 under ok-per-line streaming)."""
        return self.rx.max_unanswered

    @property
    def max_planned(self) -> int:
        """Most blocks ever queued in the planner at once."""
        return self.planner.max_planned

    @property
    def port(self) -> str:
        return self.wire.port

    # --- lifecycle -------------------------------------------------------------------------
    @property
    def banner_text(self) -> str:
        return self.build.banner

    def start(self) -> ProtocolEmulator:
        self.wire.open()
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
        self.wire.close()

    def __enter__(self) -> ProtocolEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def vanish(self) -> None:
        """Close the pty now, as when a USB cable is pulled."""
        self.vanished = True
        self._running = False
        self.wire.close()

    def crash(self) -> None:
        """The firmware stops now: the steppers stop where they are, the port stays open and
        every byte sent to it is read and ignored (a power cycle is a new emulator)."""
        with self._lock:
            if self.planner.head_started:
                self.machine.position = self.planner.live_position(self.machine.position)
            self.planner.clear()
            self._current = None
            self.crashed = True

    # --- helpers for tests --------------------------------------------------------------------
    @property
    def motion_count(self) -> int:
        """Motion lines received so far (the fault counters count these)."""
        return self._motion_count

    @property
    def planned(self) -> int:
        """Blocks in the planner now (the one executing included)."""
        return len(self.planner)

    @property
    def wco(self) -> Pos:
        """The work coordinate offset in effect (active G54–G59 + G92)."""
        return self.machine.wco

    def set_offset(self, wcs: str = "G54",
                   values: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)) -> None:
        """Set a work coordinate system's offset, as ``G10 L2`` would (a test's setup)."""
        with self._lock:
            self.machine.modal.offsets[wcs] = [float(v) for v in (tuple(values) + (0.0,) * 5)[:5]]
            self.machine.wco_dirty = True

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
        return [line for line in self.log if is_move(line)]

    # --- the firmware's main loop -----------------------------------------------------------------
    def _write(self, text: str) -> None:
        if not self.wire.is_open or self.faults.silent or self.crashed:
            return
        self.sent.append(text)
        self.sent_at.append((time.monotonic(), text))
        if not self.wire.write_line(text):
            self._running = False

    def _reply(self, text: str) -> None:
        """Answer the line being parsed (``ok``/``error:N``)."""
        self.rx.answered()
        self._write(text)

    def _loop(self) -> None:
        last = time.monotonic()
        while self._running:
            busy = bool(len(self.planner)) or self._current is not None or bool(len(self.rx))
            data = self.wire.read(0.002 if busy else 0.01)
            if data is None:
                break
            with self._lock:
                if self.crashed:
                    continue  # a dead firmware: the bytes arrive and nothing happens
                for byte in data:
                    self._receive(bytes([byte]))
                    if not self._running:
                        return
                now = time.monotonic()
                self._advance(now - last)
                last = now
                self._parse()

    def _receive(self, ch: bytes) -> None:
        """Real-time bytes act at once (grbl picks them out in the serial interrupt)."""
        if ch in (REALTIME_STATUS, REALTIME_HOLD, REALTIME_RESUME, REALTIME_RESET):
            self._realtime(ch)
        else:
            self.rx.receive(ch)

    # --- motion and alarms ------------------------------------------------------------------------
    def _advance(self, dt: float) -> None:
        """Let ``dt`` wall seconds pass: a hold decelerates, a cycle runs the planner."""
        m = self.machine
        if m.state == "Hold" and m.substate == "1":
            self._decel_left -= dt
            if self._decel_left <= 0:
                m.substate = "0"
            return
        if m.state != "Run":
            return
        remaining = math.inf if self.time_scale <= 0 else dt / self.time_scale
        f = self.faults
        m.position, alarmed = self.planner.advance(m.position, remaining, f.alarm_at_motion)
        if alarmed:
            self._alarm(f.alarm_code)
            return
        if not len(self.planner):
            m.state = "Idle"

    def _alarm(self, code: int) -> None:
        """Raise an alarm now: motion stops, the planner is flushed."""
        m = self.machine
        self.planner.clear()
        m.state, m.substate, m.alarm_code = "Alarm", "", code
        self._write(f"ALARM:{code}")
        if code in CRITICAL_ALARMS:
            m.critical = True
            self._write("[MSG:Reset to continue]")

    def _soft_limit(self) -> None:
        """A target beyond the travel: feed hold (position kept), flush, critical alarm; the
        line that asked for it gets no reply."""
        if self.planner.head_started:
            self.machine.position = self.planner.live_position(self.machine.position)
        self.rx.answered()
        self._alarm(2)

    # --- real-time commands ---------------------------------------------------------------------
    def _realtime(self, ch: bytes) -> None:
        m = self.machine
        self.realtime.append(ch.decode("ascii"))
        if ch == REALTIME_STATUS:
            self._write(self.reporter.report())
        elif ch == REALTIME_HOLD:
            if m.state == "Run":
                m.state, m.substate = "Hold", "1"
                self._decel_left = 0.05 * self.time_scale  # decelerating to a stop
                m.position = self.planner.live_position(m.position)
            elif m.state == "Idle":
                m.state, m.substate = "Hold", "0"
        elif ch == REALTIME_RESUME:
            if m.state == "Hold" and m.substate == "0":
                m.state, m.substate = ("Run" if len(self.planner) else "Idle"), ""
        elif ch == REALTIME_RESET:
            self._reset()

    def _reset(self) -> None:
        """Soft reset: flush everything; motion in progress loses the position (ALARM:3)."""
        m = self.machine
        moving = m.moving
        if m.state == "Hold" and self.planner.head_started:
            m.position = self.planner.live_position(m.position)
        self.planner.clear()
        self.rx.clear()
        self._current = None
        self._last_error = 0
        m.critical = False
        m.reset_modes()
        m.substate = ""
        if moving:
            self.resets_in_motion += 1
            m.state, m.alarm_code = "Alarm", 3
            self._write("ALARM:3")
        elif m.state != "Alarm":
            m.state = "Idle"
        self._write(self.banner_text)
        if m.state == "Alarm":
            self._write("[MSG:'$H'|'$X' to unlock]")

    # --- the line parser ---------------------------------------------------------------------
    def _parse(self) -> None:
        """Take lines off the receive buffer and process them until one must wait."""
        while self._running:
            now = time.monotonic()
            if self._current is None:
                raw = self.rx.take_line()
                if raw is None:
                    return
                if not self._accept(raw.strip(), now):
                    return
            cur = self._current
            assert cur is not None
            if now < cur.ready_at:
                return
            if not self._execute(cur, now):
                return  # blocked: planner full, or waiting for it to empty
            self._current = None

    def _accept(self, line: str, now: float) -> bool:
        """Log a received line and make it current; False if it was a vanish trigger."""
        self.log.append(line)
        self.received_at.append((now, line))
        cur = Line(line, ready_at=now + self.faults.reply_delay_s)
        if is_move(line):
            self._motion_count += 1
            cur.motion_no = self._motion_count
            f = self.faults
            if f.vanish_at_motion is not None and self._motion_count >= f.vanish_at_motion:
                self.vanish()
                return False
            if f.crash_at_motion is not None and self._motion_count >= f.crash_at_motion:
                self.crash()
                return False
        self._current = cur
        return True

    def _execute(self, cur: Line, now: float) -> bool:
        """Process the line; False while it must wait (its reply not yet written)."""
        text = strip_comment(cur.text).replace(" ", "").upper()
        grblhal = self.flavour == "grblhal"
        if text == "":
            self._last_error = 0
            self._reply("ok")
            return True
        if text.startswith("$"):
            result = self.system.run(text)
            self._last_error = result
            self._reply("ok" if result == 0 else f"error:{result}")
            return True
        if self.state == "Alarm":
            self._last_error = 9
            self._reply("error:9")
            return True
        if self._last_error and grblhal:
            self._reply(f"error:{self._last_error}")  # held until an empty line or $ or reset
            return True
        f = self.faults
        if f.error_at_motion is not None and cur.motion_no == f.error_at_motion:
            self._last_error = f.error_code if grblhal else 0
            self._reply(f"error:{f.error_code}")
            return True
        result = self.gcode.run(text, cur, now)
        if result is None:
            return False
        if result == SOFT_LIMIT:
            self._soft_limit()
            return True  # the alarm took the line (no reply)
        if grblhal:
            self._last_error = result
        self._reply("ok" if result == 0 else f"error:{result}")
        return True
