"""G-code for a 5-axis (X Y Z A B) drawing robot: pen-up travel, plunge, draw, lift.

Units mm (G21), absolute (G90). X/Y come from target-image pixels through ``px_per_mm``;
by default Y is flipped so that the machine's +Y points up the sheet (image y points down).
Z is ``pen_down_z_mm`` + the stroke's depth + the plan's z offset (negative presses the brush
into the paper, the thesis's convention); travel happens at ``pen_up_z_mm``. A is the brush's
rotation about Z and B its pitch, in degrees (0 when the plan has none). Elongations are
applied (``DrawingPlan.trajectories``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planners.types import DrawingPlan
from robodraw_core.errors import ConfigError


@dataclass(frozen=True)
class GcodeConfig:
    """Machine settings of the G-code export (mm, mm/min, degrees)."""

    pen_up_z_mm: float = field(default=5.0, metadata={"range": (-50.0, 150.0)})
    pen_down_z_mm: float = field(default=0.0, metadata={"range": (-50.0, 150.0)})
    travel_feed_mm_min: float = field(default=6000.0, metadata={"range": (1.0, 100_000.0)})
    draw_feed_mm_min: float = field(default=1500.0, metadata={"range": (1.0, 100_000.0)})
    plunge_feed_mm_min: float = field(default=300.0, metadata={"range": (1.0, 100_000.0)})
    origin_x_mm: float = 0.0
    origin_y_mm: float = 0.0
    flip_y: bool = True
    simplify_tol_px: float = field(default=0.25, metadata={"range": (0.0, 100.0)})
    """Drop points closer than this to the chord of their neighbours (Douglas–Peucker)."""
    decimals: int = field(default=3, metadata={"range": (0, 6)})
    max_x_mm: float = field(default=800.0, metadata={"range": (0.0, 10_000.0)})
    max_y_mm: float = field(default=700.0, metadata={"range": (0.0, 10_000.0)})
    """Working area (thesis platform 0.8 × 0.7 m): a plan that leaves it is refused."""


def _rdp_keep(points: np.ndarray, tol: float) -> np.ndarray:
    """Douglas–Peucker: mask of the points to keep (iterative, end points always kept)."""
    n = len(points)
    keep = np.zeros(n, bool)
    keep[0] = keep[-1] = True
    if n < 3 or tol <= 0:
        keep[:] = True
        return keep
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = points[i], points[j]
        seg = points[i + 1:j]
        ab = b - a
        ll = float(ab @ ab)
        if ll == 0:
            d = np.linalg.norm(seg - a, axis=1)
        else:
            d = np.abs(ab[0] * (seg[:, 1] - a[1]) - ab[1] * (seg[:, 0] - a[0])) / np.sqrt(ll)
        k = int(np.argmax(d))
        if d[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack.extend([(i, m), (m, j)])
    return keep


def plan_to_gcode(plan: DrawingPlan, config: GcodeConfig | None = None) -> str:
    """The plan as G-code text, one stroke after another in the plan's order."""
    cfg = config or GcodeConfig()
    if cfg.pen_up_z_mm <= cfg.pen_down_z_mm:
        raise ConfigError(f"gcode.pen_up_z_mm ({cfg.pen_up_z_mm}) must be above "
                          f"gcode.pen_down_z_mm ({cfg.pen_down_z_mm})")
    h = plan.image_shape[0]
    dec = cfg.decimals

    def f(v: float) -> str:
        s = f"{v:.{dec}f}"
        return "0" if s.strip("-0.") == "" else s

    def xy_mm(p: np.ndarray) -> tuple[float, float]:
        x = cfg.origin_x_mm + p[0] / plan.px_per_mm
        y = cfg.origin_y_mm + ((h - p[1]) if cfg.flip_y else p[1]) / plan.px_per_mm
        return x, y

    w_mm, h_mm = plan.size_mm
    if cfg.origin_x_mm + w_mm > cfg.max_x_mm or cfg.origin_y_mm + h_mm > cfg.max_y_mm:
        raise ConfigError(f"drawing of {w_mm:.1f} × {h_mm:.1f} mm at origin "
                          f"({cfg.origin_x_mm}, {cfg.origin_y_mm}) leaves the working area "
                          f"{cfg.max_x_mm} × {cfg.max_y_mm} mm")
    trajs = plan.trajectories()
    lines = [
        f"; robodraw plan: {plan.source or 'drawing'}; {len(trajs)} strokes; "
        f"{w_mm:.1f} x {h_mm:.1f} mm; pen-up travel {plan.pen_up_px() / plan.px_per_mm:.1f} mm",
        "G21 ; mm", "G90 ; absolute", "G94 ; feed per minute",
        f"G0 Z{f(cfg.pen_up_z_mm)}",
    ]
    for k, t in enumerate(trajs):
        pts = np.asarray(t.points, float)
        z = np.asarray(t.z_mm, float) + cfg.pen_down_z_mm
        a = np.zeros(len(pts)) if t.rotation_deg is None else np.asarray(t.rotation_deg, float)
        b = np.zeros(len(pts)) if t.pitch_deg is None else np.asarray(t.pitch_deg, float)
        keep = _rdp_keep(pts, cfg.simplify_tol_px)
        # keep points where depth or angles change, too
        for arr in (z, a, b):
            if len(arr) > 1:
                ch = np.abs(np.diff(arr)) > 10 ** (-dec)
                keep[1:] |= ch
                keep[:-1] |= ch
        pts, z, a, b = pts[keep], z[keep], a[keep], b[keep]
        x0, y0 = xy_mm(pts[0])
        lines.append(f"; stroke {k + 1} (id {t.stroke_id}), {len(pts)} points")
        lines.append(f"G1 X{f(x0)} Y{f(y0)} A{f(a[0])} B{f(b[0])} F{f(cfg.travel_feed_mm_min)}")
        lines.append(f"G1 Z{f(z[0])} F{f(cfg.plunge_feed_mm_min)}")
        first = True
        for p, zz, aa, bb in zip(pts[1:], z[1:], a[1:], b[1:]):
            x, y = xy_mm(p)
            feed = f" F{f(cfg.draw_feed_mm_min)}" if first else ""
            lines.append(f"G1 X{f(x)} Y{f(y)} Z{f(zz)} A{f(aa)} B{f(bb)}{feed}")
            first = False
        lines.append(f"G0 Z{f(cfg.pen_up_z_mm)}")
    lines.append("M2 ; end")
    return "\n".join(lines) + "\n"
