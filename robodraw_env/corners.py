"""Split strokes at hairpin corners: a brush cannot turn back on itself without lifting.

Extraction keeps a sharp corner inside one skeleton branch as one stroke. Drawn in one go, the
bent tuft cuts such a corner by its whole lag (the chord from where the tip is to where the
ferrule goes next), and no elongation at any junction can restore the missing corner. A brush
robot lifts there instead: the stroke is cut at the corner, and the corner becomes a node with
the two stroke ends meeting at it, which the loop checks and elongates like any junction.
"""

from __future__ import annotations

import numpy as np

from planners.types import DrawingPlan, Junction, Stroke

MAX_TURN_DEG = 75.0  # a sharper turn inside a stroke is drawn as two strokes
WINDOW_PX = 10.0  # the turn is measured between the directions this far before and after


def _turn_angles(pts: np.ndarray, window: float) -> np.ndarray:
    """Turning angle (deg) at each point between the chords ``window`` px back and ahead
    (0 where either chord is shorter than half the window: near the ends)."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = len(pts)
    idx = np.arange(n)
    a = np.searchsorted(s, s - window)
    b = np.minimum(np.searchsorted(s, s + window), n - 1)
    d1, d2 = pts - pts[a], pts[b] - pts
    n1, n2 = np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1)
    ok = (a < idx) & (b > idx) & (s - s[a] >= 0.5 * window) & (s[b] - s >= 0.5 * window)
    cosang = np.einsum("ij,ij->i", d1, d2) / np.maximum(n1 * n2, 1e-9)
    return np.where(ok, np.degrees(np.arccos(np.clip(cosang, -1.0, 1.0))), 0.0)


def split_hairpins(plan: DrawingPlan, max_turn_deg: float = MAX_TURN_DEG,
                   window_px: float = WINDOW_PX) -> DrawingPlan:
    """``plan`` with every open stroke cut at turns sharper than ``max_turn_deg``; the new
    piece follows its parent in the execution order, and a corner node (``kind="junction"``,
    the two new ends) is added for each cut."""
    plan = plan.copy()
    strokes: list[Stroke] = []
    base = list(plan.junctions)
    junctions = list(base)
    next_sid = max((s.id for s in plan.strokes), default=-1) + 1
    next_jid = max((j.id for j in plan.junctions), default=-1) + 1
    remap_end: dict[int, int] = {}  # parent stroke id → stroke id that now holds its "end"
    for s in plan.strokes:
        if s.closed or len(s.points) < 5:
            strokes.append(s)
            continue
        ang = _turn_angles(s.points, window_px)
        cuts = []
        i = 0
        while i < len(ang):
            if ang[i] > max_turn_deg:
                j = i
                while j + 1 < len(ang) and ang[j + 1] > max_turn_deg:
                    j += 1
                k = i + int(np.argmax(ang[i:j + 1]))
                if 2 <= k <= len(s.points) - 3:
                    cuts.append(k)
                i = j + 1
            else:
                i += 1
        if not cuts:
            strokes.append(s)
            continue
        bounds = [0, *cuts, len(s.points) - 1]
        pieces = []
        for a, b in zip(bounds[:-1], bounds[1:]):
            sl = slice(a, b + 1)
            z = s.z_mm if np.isscalar(s.z_mm) else np.asarray(s.z_mm)[sl]
            rot = None if s.rotation_deg is None else s.rotation_deg[sl]
            pitch = None if s.pitch_deg is None else s.pitch_deg[sl]
            pieces.append(Stroke(id=s.id if not pieces else next_sid, points=s.points[sl],
                                 z_mm=z, rotation_deg=rot, pitch_deg=pitch,
                                 width_px=s.width_px))
            if len(pieces) > 1:
                next_sid += 1
        for n, piece in enumerate(pieces):
            piece.start_node = s.start_node if n == 0 else None
            piece.end_node = s.end_node if n == len(pieces) - 1 else None
            piece.start_tangent = s.start_tangent if n == 0 else _tangent(piece.points, "start")
            piece.end_tangent = (s.end_tangent if n == len(pieces) - 1
                                 else _tangent(piece.points, "end"))
        for a, b in zip(pieces[:-1], pieces[1:]):
            jn = Junction(next_jid, a.points[-1].copy(), max(0.5 * s.width_px, 3.0), "junction",
                          [(a.id, "end"), (b.id, "start")])
            a.end_node = b.start_node = next_jid
            junctions.append(jn)
            next_jid += 1
        remap_end[s.id] = pieces[-1].id
        strokes.extend(pieces)
    if not remap_end:
        return plan
    for j in base:  # the parent's far end now belongs to its last piece
        j.ends = [(remap_end.get(sid, sid) if which == "end" else sid, which)
                  for sid, which in j.ends]
    out = plan
    out.strokes = strokes
    out.junctions = junctions
    out.meta = {**plan.meta, "hairpins_split": len(junctions) - len(base)}
    return out


def _tangent(pts: np.ndarray, which: str, reach: float = 6.0) -> np.ndarray:
    """Outward unit tangent at one end, from the chord to the point ``reach`` px inside."""
    p = pts if which == "end" else pts[::-1]
    d = np.linalg.norm(p - p[-1], axis=1)
    far = np.flatnonzero(d >= reach)
    q = p[far[-1]] if len(far) else p[0]
    t = p[-1] - q
    n = np.linalg.norm(t)
    return t / n if n > 1e-9 else np.array([1.0, 0.0])
