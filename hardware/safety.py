"""The safety envelope: every motion is checked before anything is sent, and again per line.

A plan with one point outside the envelope (X/Y/Z/A/B travel, depth below the paper, feed)
is refused whole with a :class:`SafetyError` naming the stroke, the point, the axis and the
limit; the driver re-checks each line just before writing it (defence in depth), so a
program that bypassed the plan check still cannot move the robot out of bounds.

G1 feeds are bounded here; G0 rapids run at the controller's own rate settings (GRBL's
``$110``–``$112``), which the envelope cannot see — keep those sane on the controller.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from hardware.faults import SafetyError
from hardware.profile import HardwareProfile, SafetyConfig
from hardware.protocol import AXES, ProgramLine, parse_block
from planners.types import DrawingPlan
from robodraw_core.errors import InputError

_UNITS = {"X": "mm", "Y": "mm", "Z": "mm", "A": "deg", "B": "deg"}


_MOTION_MODES = ("G0", "G1", "G2", "G3")


class SafetyEnvelope:
    """Axis ranges, the depth limit below the paper and feed limits of one robot."""

    def __init__(self, safety: SafetyConfig, pen_down_z_mm: float = 0.0) -> None:
        self.safety = safety
        self.pen_down_z_mm = float(pen_down_z_mm)
        lo = [safety.x.min, safety.y.min, safety.z.min, safety.a.min, safety.b.min]
        hi = [safety.x.max, safety.y.max, safety.z.max, safety.a.max, safety.b.max]
        depth_floor = self.pen_down_z_mm - safety.max_depth_mm
        if depth_floor > lo[2]:
            lo[2] = depth_floor
        self.lo = dict(zip(AXES, lo))
        self.hi = dict(zip(AXES, hi))
        self.reset_modal()

    def reset_modal(self) -> None:
        """Forget the motion mode and feed rate raw lines have set: the controller's state after
        power-up or a soft reset (grbl/grblHAL: G0, and no feed rate until an F word)."""
        self._motion = "G0"
        self._feed: float | None = None

    @classmethod
    def from_profile(cls, profile: HardwareProfile) -> SafetyEnvelope:
        return cls(profile.safety, profile.motion.pen_down_z_mm)

    def _limit_name(self, axis: str, low: bool) -> str:
        if axis == "Z" and low and self.lo["Z"] > self.safety.z.min:
            return (f"the depth limit {self.lo['Z']:g} mm (max_depth_mm {self.safety.max_depth_mm:g} "
                    f"below the paper at Z {self.pen_down_z_mm:g})")
        key = axis.lower()
        return f"safety.{key}.{'min' if low else 'max'} {self.lo[axis] if low else self.hi[axis]:g} {_UNITS[axis]}"

    def axis_violation(self, axis: str, value: float) -> str | None:
        """A sentence saying how ``value`` breaks ``axis``'s limit, or None when inside."""
        if not math.isfinite(value):
            return f"axis {axis} = {value} is not a finite number"
        if value < self.lo[axis] - 1e-9:
            return f"axis {axis} = {value:g} {_UNITS[axis]} is below {self._limit_name(axis, True)}"
        if value > self.hi[axis] + 1e-9:
            return f"axis {axis} = {value:g} {_UNITS[axis]} is above {self._limit_name(axis, False)}"
        return None

    def _feed_violation(self, feed: float | None, xy_move: bool) -> str | None:
        if feed is None:
            return "G1 without a feed rate (F)"
        limit = self.safety.max_feed_xy_mm_min if xy_move else self.safety.max_feed_z_mm_min
        name = "max_feed_xy_mm_min" if xy_move else "max_feed_z_mm_min"
        if not (feed > 0 and feed <= limit + 1e-9):
            return f"feed F{feed:g} mm/min outside (0, safety.{name} {limit:g}]"
        return None

    # --- single commands ------------------------------------------------------------------
    def check(self, command: ProgramLine | str) -> None:
        """Refuse one command: a :class:`ProgramLine` (full target) or a raw G-code line.

        A raw line is judged like the controller will run it: axis words without a motion
        code continue the last motion mode, and a feed move without F uses the last F a line
        set — with none set, grblHAL answers ``error:22`` to it and every later motion, so it
        is refused here."""
        if isinstance(command, ProgramLine):
            self._check_program_line(command)
            if command.is_motion:
                self._motion = "G0" if command.rapid else "G1"
                if command.feed is not None:
                    self._feed = float(command.feed)
            return
        self._check_raw(command)

    def _check_program_line(self, command: ProgramLine) -> None:
        if not command.is_motion:
            return
        assert command.target is not None
        for axis, v in zip(AXES, command.target):
            if axis in "XYZ" and math.isnan(v):
                continue  # not commanded yet: this line does not move that axis
            bad = self.axis_violation(axis, v)
            if bad:
                raise SafetyError(f"refused {command.where()} {command.text!r}: {bad}")
        if not command.rapid:
            xy = True  # a Z-only plunge/lift gets the Z limit; anything else the X/Y one
            if command.start is not None:
                d = [abs(a - b) > 1e-9 for a, b in zip(command.start, command.target)]
                xy = not (d[2] and not (d[0] or d[1]))
            bad = self._feed_violation(command.feed, xy)
            if bad:
                raise SafetyError(f"refused {command.where()} {command.text!r}: {bad}")

    def _check_raw(self, command: str) -> None:
        try:
            block = parse_block(command)
        except InputError as exc:
            raise SafetyError(f"refused {command!r}: not a line the envelope can verify ({exc})") from None
        if any(c in ("G10", "G92", "G92.1") for c in block.codes) and not block.is_motion:
            return  # sets a coordinate offset: its axis words are not a place the machine goes
        for axis in AXES:
            if axis in block.words:
                bad = self.axis_violation(axis, block.words[axis])
                if bad:
                    raise SafetyError(f"refused {command!r}: {bad}")
        modes = [c for c in block.codes if c in _MOTION_MODES]
        motion = modes[-1] if modes else self._motion
        feed = block.words.get("F", self._feed)
        xy = "X" in block.words or "Y" in block.words
        if motion != "G0" and any(a in block.words for a in AXES):
            if feed is None:
                raise SafetyError(f"refused {command!r}: {motion} without a feed rate (F), and no "
                                  "earlier line set one (the controller would answer error:22)")
            bad = self._feed_violation(feed, xy)
            if bad:
                raise SafetyError(f"refused {command!r}: {bad}"
                                  + ("" if "F" in block.words else " (the feed set by an earlier line)"))
        elif "F" in block.words and "G0" not in block.codes:
            bad = self._feed_violation(block.words["F"], xy)
            if bad:
                raise SafetyError(f"refused {command!r}: {bad}")
        if modes:
            self._motion = motion  # modal: later lines with axis words only move this way
        if "F" in block.words:
            self._feed = float(block.words["F"])

    def check_program(self, lines: Iterable[ProgramLine]) -> int:
        """Check every motion line; returns how many there are. Raises on the first bad one."""
        n = 0
        for line in lines:
            self.check(line)
            n += line.is_motion
        return n

    # --- whole plans ------------------------------------------------------------------------
    def check_plan(self, plan: DrawingPlan, profile: HardwareProfile) -> None:
        """Every trajectory point of ``plan`` (elongations and z offset applied) in machine
        coordinates; the error names stroke, point (index and image px), axis and limit."""
        from hardware.program import px_to_machine

        for k, t in enumerate(plan.trajectories()):
            pts = np.asarray(t.points, float)
            x, y = px_to_machine(pts, plan, profile)
            z = np.asarray(t.z_mm, float) + profile.motion.pen_down_z_mm
            a = np.zeros(len(pts)) if t.rotation_deg is None else np.asarray(t.rotation_deg, float)
            b = np.zeros(len(pts)) if t.pitch_deg is None else np.asarray(t.pitch_deg, float)
            for axis, vals in zip(AXES, (x, y, z, a, b)):
                lo, hi = self.lo[axis], self.hi[axis]
                bad = np.flatnonzero(~((vals >= lo - 1e-9) & (vals <= hi + 1e-9)))
                if len(bad):
                    i = int(bad[0])
                    why = self.axis_violation(axis, float(vals[i]))
                    raise SafetyError(
                        f"plan refused, nothing sent: stroke {k + 1} (id {t.stroke_id}) point {i} "
                        f"at image ({pts[i, 0]:.1f}, {pts[i, 1]:.1f}) px: {why}"
                        + (f" ({len(bad)} points of this stroke are outside)" if len(bad) > 1 else ""))
