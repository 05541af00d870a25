"""The G-code interpreter: grbl's ``gcode.c`` for the subset robodraw's programs use.

Validates a block as grbl does (unsupported codes, missing axes, modal-group conflicts),
applies modal state and work offsets, and queues moves in the planner. It returns grbl's
status code and never writes to the wire, so the controller alone decides what is answered
and when (error persistence, alarms, waits).
"""

from __future__ import annotations

from dataclasses import dataclass

from hardware.emulator.machine import Build, Pos
from hardware.emulator.planner import Block, Planner, block_time
from hardware.emulator.state import WCS, MachineState
from hardware.protocol import AXES, parse_block
from robodraw_core.errors import InputError

SUPPORTED = {"G0", "G1", "G4", "G10", "G17", "G21", "G53", "G54", "G55", "G56", "G57", "G58",
             "G59", "G90", "G92", "G92.1", "G94", "M2", "M30", "M5", "M9"}
SYNC = {"G4", "G10", "M2", "M30"}
"""Codes that wait for the planner to empty first (``protocol_buffer_synchronize``)."""
_AXIS_GROUP = ("G0", "G1", "G4", "G10", "G92", "G92.1")
OK = 0
SOFT_LIMIT = -1
"""The target is outside the machine's travel: the caller raises ``ALARM:2`` (no reply)."""
WAIT = None
"""The line cannot complete yet (planner full, dwell running, waiting for Idle)."""


@dataclass
class Line:
    """The received line being processed (it may wait over several parser passes)."""

    text: str
    motion_no: int = 0
    """1-based count among motion lines (0: not a motion); the fault triggers use it."""
    ready_at: float = 0.0
    dwell_until: float | None = None


def is_move(line: str) -> bool:
    """A G0/G1 move, modal moves (axis words only) included."""
    try:
        b = parse_block(line)
    except InputError:
        return False
    return b.is_motion or (not b.codes and any(a in b.words for a in AXES))


class GcodeInterpreter:
    """Executes G-code blocks against the shared machine state and planner."""

    def __init__(self, build: Build, machine: MachineState, planner: Planner) -> None:
        self.build = build
        self.machine = machine
        self.planner = planner
        self.targets: list[Pos] = []
        """Machine target of every motion accepted into the planner."""

    def run(self, text: str, cur: Line, now: float) -> int | None:
        """OK, an error code, SOFT_LIMIT or WAIT (None) for one upper-cased block."""
        try:
            block = parse_block(text)
        except InputError:
            return 2
        codes, words = block.codes, block.words
        err = self._invalid(codes, words)
        if err:
            return err
        sync = SYNC if self.build.program_end_waits else SYNC - {"M2", "M30"}
        if any(c in sync for c in codes) and (len(self.planner) or self.machine.state != "Idle"):
            return WAIT  # protocol_buffer_synchronize(): wait for all motion to finish
        if "G4" in codes:
            return self._dwell(words, cur, now)
        err = self._modes(codes, words)
        if err:
            return err
        done = self._offsets(codes, words)
        if done is not None:
            return done
        return self._motion(codes, words, cur)

    def _invalid(self, codes: tuple[str, ...], words: dict[str, float]) -> int:
        """grbl's error for a block it refuses before changing anything (0: none)."""
        for c in codes:
            if c not in SUPPORTED:
                return 20
        for w in words:
            if w in AXES and w not in self.build.axes:
                return 36 if self.build.flavour == "grblhal" else 20
            if w not in AXES and w not in "FPL":
                return 20
        if sum(c in ("G0", "G1") for c in codes) > 1:
            return 21
        if sum(c in _AXIS_GROUP for c in codes) > 1 and any(a in words for a in AXES):
            return 24
        return 0

    def _dwell(self, words: dict[str, float], cur: Line, now: float) -> int | None:
        """``G4 P<s>``: the ok comes once the dwell has passed (scaled like motion)."""
        if "P" not in words:
            return 28
        if cur.dwell_until is None:
            cur.dwell_until = now + words["P"] * max(self.build.time_scale, 0.0)
        if now < cur.dwell_until:
            return WAIT
        return OK

    def _modes(self, codes: tuple[str, ...], words: dict[str, float]) -> int:
        """Coordinate system select and feed rate (0, or the error for a bad feed)."""
        p = self.machine.modal
        for c in codes:
            if c in WCS:
                p.wcs = c
                self.machine.wco_dirty = True
        if "F" in words:
            if words["F"] <= 0:
                return 4
            p.feed = words["F"]
        return 0

    def _offsets(self, codes: tuple[str, ...], words: dict[str, float]) -> int | None:
        """``G10 L2/L20``, ``G92.1``, ``G92``: the block's result, or None if none is here."""
        m, p = self.machine, self.machine.modal
        if "G10" in codes:
            n = int(words.get("P", 1)) or WCS.index(p.wcs) + 1
            if not 1 <= n <= 6:
                return 29
            wcs = WCS[n - 1]
            for k, a in enumerate(AXES):
                if a in words:
                    if int(words.get("L", 2)) == 20:
                        p.offsets[wcs][k] = m.position[k] - p.g92[k] - words[a]
                    else:
                        p.offsets[wcs][k] = words[a]
            m.wco_dirty = True
            return OK
        if "G92.1" in codes:
            p.g92 = [0.0] * 5
            m.wco_dirty = True
            return OK
        if "G92" in codes:
            end = self.planner.end(m.position)
            for k, a in enumerate(AXES):
                if a in words:
                    p.g92[k] = end[k] - p.offsets[p.wcs][k] - words[a]
            m.wco_dirty = True
            return OK
        return None

    def _motion(self, codes: tuple[str, ...], words: dict[str, float], cur: Line) -> int | None:
        """Motion mode, program end, and queueing a move (WAIT while the planner is full)."""
        m, p = self.machine, self.machine.modal
        for c in codes:
            if c in ("G0", "G1"):
                p.motion = c
        if any(c in ("M2", "M30") for c in codes):
            p.motion, p.wcs, p.absolute = "G1", "G54", True  # program end resets these modes
            m.wco_dirty = True
            return OK
        if not any(a in words for a in AXES):
            return OK
        if "G53" in codes and not any(c in ("G0", "G1") for c in codes) and \
                p.motion not in ("G0", "G1"):
            return 30
        if p.motion == "G1" and p.feed <= 0:
            return 22
        if self.planner.full:
            return WAIT  # planner full: the parser waits, and so does this line's ok
        end = self.planner.end(m.position)
        target = self._target(end, codes, words)
        if m.settings.get(20, 0) and not self._within_travel(target):
            return SOFT_LIMIT
        feed = None if p.motion == "G0" else p.feed
        self.planner.push(Block(target, block_time(m.settings, end, target, feed), cur.motion_no))
        self.targets.append(target)
        if m.state == "Idle":
            m.state = "Run"  # auto cycle start
        return OK

    def _target(self, end: Pos, codes: tuple[str, ...], words: dict[str, float]) -> Pos:
        """The block's machine target: its words through the work offset (none under G53);
        axes it does not name stay where the queued motion ends."""
        p = self.machine.modal
        machine = "G53" in codes
        target = list(end)
        for k, a in enumerate(AXES):
            if a in words:
                off = 0.0 if machine else p.offsets[p.wcs][k] + p.g92[k]
                target[k] = words[a] + off
        return tuple(target)  # type: ignore[return-value]

    def _within_travel(self, target: Pos) -> bool:
        lim = self.build.limits
        return all(lim.lo[k] - 1e-9 <= v <= lim.hi[k] + 1e-9
                   for k, v in enumerate(target) if AXES[k] in self.build.axes)
