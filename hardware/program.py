"""From a DrawingPlan to the lines the robot receives, via the project's one G-code exporter.

The machine program is :func:`planners.export_gcode.plan_to_gcode` configured from the
hardware profile (sheet placement, pen heights, feeds) plus a final park move, parsed into
:class:`ProgramLine` objects that know their full target and stroke for the safety checks.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from hardware.profile import HardwareProfile
from hardware.protocol import AXES, ProgramLine, motion_line, parse_program
from planners.export_gcode import GcodeConfig, plan_to_gcode
from planners.types import DrawingPlan


def px_to_machine(points: np.ndarray, plan: DrawingPlan, profile: HardwareProfile
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Machine (X, Y) mm of target-image pixels (x right, y down) on this profile's sheet."""
    p = np.atleast_2d(np.asarray(points, float))
    s = profile.sheet
    x = s.origin_x_mm + p[:, 0] / plan.px_per_mm
    dy = p[:, 1] / plan.px_per_mm
    y = s.origin_y_mm - dy if s.flip_y else s.origin_y_mm + dy
    return x, y


def gcode_config(plan: DrawingPlan, profile: HardwareProfile) -> GcodeConfig:
    """The exporter's settings for this profile (its working-area check is left to the envelope)."""
    m, s = profile.motion, profile.sheet
    h_mm = plan.image_shape[0] / plan.px_per_mm
    # the exporter places image row h (bottom) at origin_y when flipping
    origin_y = s.origin_y_mm - h_mm if s.flip_y else s.origin_y_mm
    return GcodeConfig(pen_up_z_mm=m.pen_up_z_mm, pen_down_z_mm=m.pen_down_z_mm,
                       travel_feed_mm_min=m.travel_feed_mm_min, draw_feed_mm_min=m.draw_feed_mm_min,
                       plunge_feed_mm_min=m.plunge_feed_mm_min, origin_x_mm=s.origin_x_mm,
                       origin_y_mm=origin_y, flip_y=s.flip_y, simplify_tol_px=m.simplify_tol_px,
                       decimals=m.decimals, max_x_mm=1e4, max_y_mm=1e4)


@dataclass(frozen=True)
class MachineRates:
    """Per-axis max rate (mm/min or deg/min, grbl ``$110``+) and acceleration (``$120``+, /s²)."""

    max_rate: tuple[float, ...] = (10000.0, 10000.0, 3000.0, 20000.0, 20000.0)
    accel: tuple[float, ...] = (500.0, 500.0, 200.0, 1000.0, 1000.0)

    @classmethod
    def from_settings(cls, settings: dict[int, float]) -> MachineRates:
        d = cls()
        rate = tuple(settings.get(110 + k, d.max_rate[k]) or d.max_rate[k] for k in range(5))
        acc = tuple(settings.get(120 + k, d.accel[k]) or d.accel[k] for k in range(5))
        return cls(rate, acc)


TIME_MARGIN = 1.5
TIME_SLACK_S = 10.0


def move_time_s(start: tuple[float, ...], target: tuple[float, ...], feed: float | None,
                rates: MachineRates) -> float:
    """Upper bound of one move's time: a rest-to-rest trapezoid (a planner that blends
    corners is only faster). ``feed`` None: a rapid at the axes' max rates."""
    d = [t - s for s, t in zip(start, target) if not (math.isnan(s) or math.isnan(t))]
    length = math.sqrt(sum(v * v for v in d))
    if length <= 0:
        return 0.0
    v_max = a_max = math.inf
    for k, v in enumerate(d):
        u = abs(v) / length
        if u > 1e-12:
            v_max = min(v_max, rates.max_rate[k] / 60.0 / u)
            a_max = min(a_max, rates.accel[k] / u)
    v = v_max if feed is None else min(v_max, feed / 60.0)
    return length / v + v / a_max if length >= v * v / a_max else 2.0 * math.sqrt(length / a_max)


@dataclass
class Program:
    """The lines of one execution and the G-code text they came from."""

    lines: list[ProgramLine]
    text: str
    axes: str = "XYZAB"
    """The axis words the lines carry (those the controller has and the plan uses)."""

    @property
    def motion_lines(self) -> list[ProgramLine]:
        return [ln for ln in self.lines if ln.is_motion]

    def motion_time_s(self, rates: MachineRates | None = None) -> float:
        """Upper bound of the time all its motion takes (from its lengths and feeds)."""
        rates = rates or MachineRates()
        total = 0.0
        for ln in self.motion_lines:
            if ln.start is not None and ln.target is not None:
                total += move_time_s(ln.start, ln.target, None if ln.rapid else ln.feed, rates)
        return total

    def time_limit_s(self, rates: MachineRates | None = None) -> float:
        """How long the whole program may take before the wait gives up."""
        return TIME_MARGIN * self.motion_time_s(rates) + TIME_SLACK_S


def _g53(line: str, machine: bool) -> str:
    return ("G53 " + line) if machine else line


def lift_line(profile: HardwareProfile) -> str:
    """Rapid up to pen-up height (in machine coordinates when the profile uses G53)."""
    return _g53(motion_line({"Z": profile.motion.pen_up_z_mm}, rapid=True,
                            decimals=profile.motion.decimals), profile.serial.work_offsets == "g53")


def park_line(profile: HardwareProfile) -> str | None:
    """Rapid to the park position at the current (pen-up) height, or None when not configured."""
    m = profile.motion
    if m.park_x_mm is None or m.park_y_mm is None:
        return None
    return _g53(motion_line({"X": m.park_x_mm, "Y": m.park_y_mm}, rapid=True, decimals=m.decimals),
                profile.serial.work_offsets == "g53")


def plan_axes(plan: DrawingPlan, decimals: int = 3) -> str:
    """The axes ``plan`` needs: X Y Z, plus A where it rotates the brush, B where it pitches it."""
    tol = 0.5 * 10 ** (-decimals)
    used = "XYZ"
    for letter, attr in (("A", "rotation_deg"), ("B", "pitch_deg")):
        for t in plan.trajectories():
            v = getattr(t, attr)
            if v is not None and np.any(np.abs(np.asarray(v, float)) > tol):
                used += letter
                break
    return used


def emitted_axes(plan: DrawingPlan, profile: HardwareProfile, controller_axes: str,
                 start: tuple[float, ...] | None = None) -> str:
    """Axis words to send: X Y Z, and A/B where the plan uses them or where the machine
    stands off 0 on them (the plan assumes 0 there). Raises SafetyError when the plan needs
    an axis the controller or the profile does not have (nothing has moved)."""
    from hardware.faults import SafetyError

    have = "".join(a for a in AXES if a in controller_axes.upper() and a in profile.serial.axes.upper())
    need = plan_axes(plan, profile.motion.decimals)
    missing = [a for a in need if a not in have]
    if missing:
        what = {"A": "brush rotation (A)", "B": "brush pitch (B)", "Z": "Z", "X": "X", "Y": "Y"}
        raise SafetyError(f"plan refused, nothing sent: it needs {', '.join(what[a] for a in missing)}, "
                          f"but the controller has axes {controller_axes} and the profile "
                          f"serial.axes {profile.serial.axes}")
    out = "XYZ"
    for k, a in ((3, "A"), (4, "B")):
        if a in have and (a in need or (start is not None and abs(start[k]) > 1e-9)):
            out += a
    return out


_AXIS_WORD = {a: re.compile(rf"\s*\b{a}[-+]?(?:\d+\.?\d*|\.\d+)") for a in AXES}


def _rewrite(text: str, axes: str, machine: bool) -> str:
    """Drop words of axes not in ``axes``; prefix moves with G53 when ``machine``."""
    out = []
    for raw in text.splitlines():
        code, sep, comment = raw.partition(";")
        for a in AXES:
            if a not in axes:
                code = _AXIS_WORD[a].sub("", code)
        stripped = code.strip()
        if machine and re.match(r"G[01]\b", stripped):
            code = "G53 " + stripped + (" " if sep else "")
        out.append(code + sep + comment if sep else code.rstrip())
    return "\n".join(out) + "\n"


def build_program(plan: DrawingPlan, profile: HardwareProfile,
                  start: tuple[float, float, float, float, float] | None = None,
                  axes: str = "XYZAB") -> Program:
    """The machine program for ``plan``: exporter output, then park at pen-up height; only
    the words of ``axes``, and every move in machine coordinates (G53) when the profile's
    ``serial.work_offsets`` is ``g53``."""
    text = plan_to_gcode(plan, gcode_config(plan, profile))
    park = park_line(profile)
    if park is not None:
        body, end = text.rstrip("\n").rsplit("\n", 1)
        text = f"{body}\n{lift_line(profile)}\n{park} ; park out of the camera's view\n{end}\n"
    text = _rewrite(text, axes, profile.serial.work_offsets == "g53")
    return Program(parse_program(text, start), text, axes)
