"""From a DrawingPlan to the lines the robot receives, via the project's one G-code exporter.

The machine program is :func:`planners.export_gcode.plan_to_gcode` configured from the
hardware profile (sheet placement, pen heights, feeds) plus a final park move, parsed into
:class:`ProgramLine` objects that know their full target and stroke for the safety checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hardware.profile import HardwareProfile
from hardware.protocol import ProgramLine, motion_line, parse_program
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


@dataclass
class Program:
    """The lines of one execution and the G-code text they came from."""

    lines: list[ProgramLine]
    text: str

    @property
    def motion_lines(self) -> list[ProgramLine]:
        return [ln for ln in self.lines if ln.is_motion]


def lift_line(profile: HardwareProfile) -> str:
    return motion_line({"Z": profile.motion.pen_up_z_mm}, rapid=True, decimals=profile.motion.decimals)


def park_line(profile: HardwareProfile) -> str | None:
    """Rapid to the park position at the current (pen-up) height, or None when not configured."""
    m = profile.motion
    if m.park_x_mm is None or m.park_y_mm is None:
        return None
    return motion_line({"X": m.park_x_mm, "Y": m.park_y_mm}, rapid=True, decimals=m.decimals)


def build_program(plan: DrawingPlan, profile: HardwareProfile,
                  start: tuple[float, float, float, float, float] | None = None) -> Program:
    """The machine program for ``plan``: exporter output, then park at pen-up height."""
    text = plan_to_gcode(plan, gcode_config(plan, profile))
    park = park_line(profile)
    if park is not None:
        body, end = text.rstrip("\n").rsplit("\n", 1)
        text = f"{body}\n{lift_line(profile)}\n{park} ; park out of the camera's view\n{end}\n"
    return Program(parse_program(text, start), text)
