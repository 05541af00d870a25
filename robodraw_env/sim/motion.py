"""The holder's motion along a stroke: feed with acceleration limits, slower in bends.

A motion controller (grbl-class) does not move at the commanded feed everywhere: it starts and
stops at rest with bounded acceleration and slows where the path bends (centripetal limit
v ≤ √(a ρ)). The brush's lag and its end offset depend on that speed, so short strokes, tight
hooks and the last millimetres before a junction are drawn differently from a long straight
line. Output: holder samples every ``dt`` seconds, and the per-sample values carried along.
"""

from __future__ import annotations

import numpy as np

FINE_MM = 0.1  # arc-length spacing of the speed profile


def time_parametrize(points_mm: np.ndarray, feed_mm_s: float, accel_mm_s2: float, dt: float,
                     *values: np.ndarray | None) -> tuple[np.ndarray, list[np.ndarray | None]]:
    """Holder positions (N, 2) every ``dt`` s along the polyline, and ``values`` at them.

    ``accel_mm_s2 <= 0`` means constant feed (no ramps, no slowing in bends).
    """
    pts = np.asarray(points_mm, float)
    vals_in = [None if v is None else np.asarray(v, float) for v in values]
    if len(pts) < 2:
        return pts[:1].copy(), [None if v is None else v[:1].copy() for v in vals_in]
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(s[-1])
    if total <= 1e-9:
        return pts[:1].copy(), [None if v is None else v[:1].copy() for v in vals_in]
    n = max(2, int(np.ceil(total / FINE_MM)) + 1)
    sf = np.linspace(0.0, total, n)
    xy = np.stack([np.interp(sf, s, pts[:, 0]), np.interp(sf, s, pts[:, 1])], axis=1)
    ds = total / (n - 1)
    if accel_mm_s2 > 0:
        vmax = np.full(n, float(feed_mm_s))
        if n >= 3:
            # turning angle per fine step over a ±0.5 mm window → curvature → bend limit
            w = max(1, int(round(0.5 / ds)))
            a = xy[np.maximum(np.arange(n) - w, 0)]
            b = xy[np.minimum(np.arange(n) + w, n - 1)]
            d1, d2 = xy - a, b - xy
            cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
            dot = np.einsum("ij,ij->i", d1, d2)
            ang = np.abs(np.arctan2(cross, dot))
            span = np.linalg.norm(d1, axis=1) + np.linalg.norm(d2, axis=1)
            curv = np.where(span > 1e-9, 2.0 * ang / np.maximum(span, 1e-9), 0.0)
            vmax = np.minimum(vmax, np.sqrt(accel_mm_s2 / np.maximum(curv, 1e-9)))
        u = vmax ** 2
        u[0] = u[-1] = 0.0
        c = 2.0 * accel_mm_s2 * ds
        i = np.arange(n)
        # v² may grow by c per step: u_i = min_j≤i (U_j + c (i − j)), a running minimum
        u = np.minimum(u, c * i + np.minimum.accumulate(u - c * i))  # accelerate from rest
        rev = u[::-1]
        u = np.minimum(rev, c * i + np.minimum.accumulate(rev - c * i))[::-1]  # stop at the end
        v = np.sqrt(np.maximum(u, 0.0))
        vm = 0.5 * (v[1:] + v[:-1])
        t = np.concatenate([[0.0], np.cumsum(ds / np.maximum(vm, 1e-6))])
    else:
        t = sf / feed_mm_s
    m = max(2, int(np.ceil(t[-1] / dt)) + 1)
    tq = np.minimum(np.arange(m) * dt, t[-1])
    sq = np.interp(tq, t, sf)
    out = np.stack([np.interp(sq, s, pts[:, 0]), np.interp(sq, s, pts[:, 1])], axis=1)
    return out, [None if v is None else np.interp(sq, s, v) for v in vals_in]
