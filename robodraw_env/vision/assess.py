"""Assess an execution against the original (thesis §4.4, §5.2), in the reference frame.

What every correction decision stands on: O_r (executed ink outside the original), R_o
(original ink not covered), IoU/F1, the thickness check in its physically consistent form
(docs/thesis-errata.md §1–2: press more while O_r/R_o < 0.3; accept inside a band), junction
connectivity by the skeleton's branch points inside each junction's MIC disc (Fig 4.10, 5.5a)
plus a check that every stroke arm meeting there is linked, stroke-end coverage and the gap
from an uncovered end to where the ink stops (§5.2B), and stroke widths (Fig 4.13–4.14).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from skimage.morphology import skeletonize

from planners.types import DrawingPlan, Stroke
from robodraw_core.errors import InputError
from robodraw_core.lru import LRU
from robodraw_env.vision.strokes import (
    EndError,
    StrokeMeasure,
    StrokeMeasureConfig,
    mask_key,
    mask_pixels,
    measure_strokes,
    resample_polyline,
    sample_mask,
)

EndKey = tuple[int, str]


@dataclass(frozen=True)
class AssessConfig:
    """Acceptance and measurement settings (``configs/vision.yaml`` section ``assess``)."""

    thickness_threshold: float = field(default=0.3, metadata={"range": (0.0, 100.0)})  # press more while O_r/R_o < this
    thickness_upper: float = field(default=3.0, metadata={"range": (0.0, 1e9)})  # accept only while O_r/R_o <= this
    min_iou: float = field(default=0.4, metadata={"range": (0.0, 1.0)})  # and IoU >= this
    # O_r/R_o is noise when R_o is tiny (a near-perfect execution): "too thin" needs R_o above
    # this fraction of the original's ink ...
    thickness_deadband: float = field(default=0.05, metadata={"range": (0.0, 1.0)})
    # ... and once strokes cover the original, R_o -> 0 and O_r/R_o explodes for a stroke only a
    # pixel too wide: "too thick" also needs O_r above this fraction of the original's ink
    thick_min_excess: float = field(default=0.5, metadata={"range": (0.0, 100.0)})
    require_ends_covered: bool = False  # the thesis terminates on thickness + junctions only
    junction_disc_scale: float = field(default=1.0, metadata={"range": (0.1, 10.0)})  # disc = scale × MIC radius
    junction_disc_min_px: float = field(default=3.0, metadata={"range": (0.0, 100.0)})
    check_all_arms: bool = True  # also require every stroke meeting there to be linked in the disc
    arm_margin_px: float = field(default=2.0, metadata={"range": (0.0, 50.0)})  # arms sampled this far out of the disc
    end_tolerance_px: float = field(default=1.5, metadata={"range": (0.0, 50.0)})  # an end is covered within this
    # --- the faithful acceptance ("looks like the target"): judged per stroke and per end
    acceptance: Literal["thesis", "faithful"] = "thesis"
    measure_strokes: bool = True  # per-stroke measures (needed by faithful and strokes)
    stations: int = field(default=6, metadata={"range": (1, 32)})
    tolerance_mm: float = field(default=0.3, metadata={"range": (0.0, 10.0)})  # tolerant F1: one camera px
    end_short_mm: float = field(default=1.0, metadata={"range": (0.0, 20.0)})  # a free end reached within this
    end_over_mm: float = field(default=1.0, metadata={"range": (0.0, 20.0)})  # ... and not overshot by more
    width_tolerance: float = field(default=0.15, metadata={"range": (0.0, 10.0)})  # stroke width within ±15 % ...
    width_tolerance_mm: float = field(default=0.3, metadata={"range": (0.0, 10.0)})  # ... or one camera px
    centreline_mm: float = field(default=0.5, metadata={"range": (0.0, 20.0)})  # p95 deviation within this ...
    centreline_width_frac: float = field(default=0.25, metadata={"range": (0.0, 10.0)})  # ... or width/4
    min_coverage: float = field(default=0.95, metadata={"range": (0.0, 1.0)})  # of a stroke's sections inked


@dataclass
class Assessment:
    O_r: int
    R_o: int
    iou: float
    f1: float
    thickness_ratio: float  # (O_r + 1) / (R_o + 1): O_r / R_o, finite when R_o = 0
    too_thin: bool
    too_thick: bool
    junction_connected: dict[int, bool]
    end_covered: dict[EndKey, bool]
    end_gap_px: dict[EndKey, float]
    width_px: float
    target_width_px: float
    accepted: bool
    reasons: list[str] = field(default_factory=list)  # why not accepted (empty when accepted)
    f1_tolerant: float = 0.0  # F1 with ink matched within ``tolerance_mm`` (BSDS boundary style)
    strokes: dict[int, StrokeMeasure] = field(default_factory=dict)
    ends: dict[EndKey, EndError] = field(default_factory=dict)  # free ends vs the target's tip
    faithful: bool = False  # the faithful criterion holds (whichever one accepts)
    faithful_reasons: list[str] = field(default_factory=list)

    def stroke_summary(self, px_per_mm: float, short_mm: float = 1.0, over_mm: float = 1.0
                       ) -> dict[str, float | int | None]:
        """Whole-drawing figures of the per-stroke measures (mm): what the compare report
        shows. ``ends_reached``: free ends within ``short_mm`` of the target's tip and not
        past it by more than ``over_mm``; width error: mean |executed / target − 1| over
        strokes; centreline: the worst stroke's 95th percentile and the mean deviation."""
        ms = [m for m in self.strokes.values() if m.measured]
        ends = list(self.ends.values())
        reached = sum(e.short_px <= short_mm * px_per_mm and e.over_px <= over_mm * px_per_mm
                      for e in ends)
        out: dict[str, float | int | None] = {
            "strokes_measured": len(ms),
            "width_error": (float(np.mean([abs(m.width_ratio - 1.0) for m in ms]))
                            if ms else None),
            "centreline_p95_mm": (float(np.max([m.deviation_p95_px for m in ms])) / px_per_mm
                                  if ms else None),
            "centreline_mean_mm": (float(np.mean([m.deviation_mean_px for m in ms])) / px_per_mm
                                   if ms else None),
            "ends_free": len(ends),
            "ends_reached": int(reached),
            "end_short_mm": (float(np.max([e.short_px for e in ends])) / px_per_mm
                             if ends else None),
            "end_over_mm": (float(np.max([e.over_px for e in ends])) / px_per_mm
                            if ends else None),
        }
        return out

    @property
    def n_connected(self) -> int:
        return sum(self.junction_connected.values())

    def to_dict(self) -> dict:
        def k(key: EndKey) -> str:
            return f"{key[0]}:{key[1]}"
        return {
            "O_r": int(self.O_r), "R_o": int(self.R_o), "iou": float(self.iou), "f1": float(self.f1),
            "thickness_ratio": float(self.thickness_ratio), "too_thin": bool(self.too_thin),
            "too_thick": bool(self.too_thick),
            "junction_connected": {str(j): bool(v) for j, v in self.junction_connected.items()},
            "junctions_connected": self.n_connected, "junctions_total": len(self.junction_connected),
            "end_covered": {k(e): bool(v) for e, v in self.end_covered.items()},
            "end_gap_px": {k(e): round(float(v), 3) for e, v in self.end_gap_px.items()},
            "width_px": float(self.width_px), "target_width_px": float(self.target_width_px),
            "accepted": bool(self.accepted), "reasons": list(self.reasons),
            "f1_tolerant": float(self.f1_tolerant), "faithful": bool(self.faithful),
            "faithful_reasons": list(self.faithful_reasons),
            "strokes": [m.to_dict() for m in self.strokes.values()],
            "ends": {k(e): {"short_px": round(v.short_px, 3), "over_px": round(v.over_px, 3)}
                     for e, v in self.ends.items()},
        }


# --- skeleton helpers -------------------------------------------------------------------------

_RING = ((-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1))


def _ring_crossings(padded: np.ndarray, ring: list[tuple[int, int]], shape: tuple[int, int]
                    ) -> np.ndarray:
    """Per position, the 0 → 1 transitions going once round ``ring`` (offsets into
    ``padded``, in order): the number of branches leaving there."""
    h, w = shape
    vals = [padded[dy:dy + h, dx:dx + w] for dy, dx in ring]
    out = np.zeros((h, w), np.uint8)
    for a, b in zip(vals, vals[1:] + vals[:1]):
        out += (a == 0) & (b == 1)
    return out


def branch_points(skel: np.ndarray) -> np.ndarray:
    """Bool map of skeleton pixels where ≥ 3 branches leave (crossing number of the 8-ring)."""
    s = np.pad(skel.astype(np.uint8), 1)
    crossings = _ring_crossings(s, [(1 + dy, 1 + dx) for dy, dx in _RING], skel.shape)
    # a pixel with many neighbours but few crossings is a blob corner, not a branch ...
    out = skel & (crossings >= 3)
    # ... except where four arms meet in a 2 × 2 block of skeleton (a thick X thins to one):
    # no pixel of the block has three crossings, the block's own 12-pixel ring has
    b = s[1:-1, 1:-1].astype(bool)
    block = b[:-1, :-1] & b[:-1, 1:] & b[1:, :-1] & b[1:, 1:]
    if block.any():
        p2 = np.pad(skel.astype(np.uint8), 2)
        ring12 = ((0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3), (3, 2), (3, 1),
                  (3, 0), (2, 0), (1, 0))
        # block at (y, x) covers skel[y:y+2, x:x+2]; its ring starts at p2 offset (y+1, x+1)
        cross = _ring_crossings(p2, [(1 + dy, 1 + dx) for dy, dx in ring12], block.shape)
        hit = block & (cross >= 3)
        if hit.any():
            ys, xs = np.nonzero(hit)
            for dy in (0, 1):
                for dx in (0, 1):
                    out[ys + dy, xs + dx] = True
    return out


def _widths(mask: np.ndarray, skel: np.ndarray) -> float:
    """Median local width (px): twice the distance transform on the skeleton, less half a pixel."""
    if not skel.any():
        return 0.0
    ys, xs = np.nonzero(mask)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    m = np.pad(mask[y0:y1, x0:x1].astype(np.uint8), 1)
    d = cv2.distanceTransform(m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    return float(np.median(2.0 * d[skel[y0:y1, x0:x1]] - 1.0))


def _skeleton(mask: np.ndarray) -> np.ndarray:
    """Skeleton of ``mask``, computed on its bounding box only (thinning costs per pixel)."""
    ys = np.flatnonzero(mask.any(axis=1))
    xs = np.flatnonzero(mask.any(axis=0))
    out = np.zeros_like(mask)
    if len(ys) == 0:
        return out
    y0, y1 = max(ys[0] - 1, 0), ys[-1] + 2
    x0, x1 = max(xs[0] - 1, 0), xs[-1] + 2
    out[y0:y1, x0:x1] = skeletonize(mask[y0:y1, x0:x1])
    return out


@dataclass
class _TargetInfo:
    n_ink: int
    width_px: float
    dist: np.ndarray | None = None  # px from the nearest target ink (for the tolerant F1)
    # a free end's inward path from the target's tip: (its pixels, its arc length), by
    # (stroke points, end, reach) — only the executed ink on it changes between executions
    end_paths: LRU[tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = field(
        default_factory=lambda: LRU(4096))


_CACHE: LRU[_TargetInfo] = LRU(32)


def _target_info(target: np.ndarray) -> _TargetInfo:
    """Per-target analysis, cached: the env assesses the same target every step."""
    return _CACHE.get_or_make(mask_key(target), lambda: _TargetInfo(
        int(np.count_nonzero(target)), _widths(target, _skeleton(target))))


# --- junctions --------------------------------------------------------------------------------

def _arm_points(pts: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Where a polyline (resampled every 0.5 px) crosses the circle (``centre``, ``radius``).

    One point per arm: a stroke ending at the junction gives one crossing, one passing
    through it two.
    """
    if len(pts) < 2:
        return np.zeros((0, 2))
    d = np.linalg.norm(pts - centre, axis=1) - radius
    out = d >= 0  # (a sample exactly on the circle is outside: one crossing, not two)
    k = np.nonzero(out[:-1] != out[1:])[0]
    return pts[k + 1] if len(k) else np.zeros((0, 2))


def _box_near(boxes: dict[int, np.ndarray] | None, sid: int, cx: float, cy: float,
              reach: float) -> bool:
    """False only when stroke ``sid``'s bounding box (x0, y0, x1, y1) is farther than
    ``reach`` from (cx, cy) along x or y — then so is every point of it (the test skips the
    stroke's points without changing what is kept)."""
    if boxes is None:
        return True
    b = boxes[sid]
    return not (b[0] - cx > reach or cx - b[2] > reach or b[1] - cy > reach or cy - b[3] > reach)


def _junction_connected(executed: np.ndarray, skel: np.ndarray, dense: dict[int, np.ndarray],
                        j, cfg: AssessConfig, half_width: float,
                        target: np.ndarray | None = None,
                        boxes: dict[int, np.ndarray] | None = None) -> bool:
    h, w = executed.shape
    R = max(j.radius * cfg.junction_disc_scale, cfg.junction_disc_min_px)
    # arms are sampled beyond the other strokes' ink: a missing arm must not be "found" on the
    # edge of a thick stroke crossing the disc
    R2 = max(R, half_width) + cfg.arm_margin_px
    cx, cy = float(j.xy[0]), float(j.xy[1])
    x0, x1 = max(int(np.floor(cx - R2 - 2)), 0), min(int(np.ceil(cx + R2 + 2)) + 1, w)
    y0, y1 = max(int(np.floor(cy - R2 - 2)), 0), min(int(np.ceil(cy + R2 + 2)) + 1, h)
    if x0 >= x1 or y0 >= y1:
        return False
    yy, xx = np.mgrid[y0:y1, x0:x1]
    r2 = (xx - cx) ** 2 + (yy - cy) ** 2
    # every stroke near the junction is an arm, the ones passing through as well as the ones
    # ending here: a T whose stem stops short is open even though the bar crosses the disc
    near = [sid for sid, pts in dense.items() if len(pts) and _box_near(boxes, sid, cx, cy, R2 + 1.0)]
    arms = {sid: _arm_points(dense[sid], j.xy, R2) for sid in near
            if np.min(np.abs(dense[sid] - j.xy).max(axis=1)) <= R2 + 1.0}
    # a stub that ends just past the junction (a free end, or another junction's end) is
    # judged at its own end, not here: its arm is left out
    ends_here = set(j.ends)
    for sid in list(arms):
        st = dense[sid]
        for which, e in (("start", st[0]), ("end", st[-1])):
            de = float(np.linalg.norm(e - j.xy))
            if (sid, which) not in ends_here and de < 2.0 * R2 and len(arms[sid]):
                keep = np.linalg.norm(arms[sid] - e, axis=1) >= de
                arms[sid] = arms[sid][keep]
    if target is not None:  # only arms that the original joins here (not a stroke nearby)
        tin = (target[y0:y1, x0:x1] & (r2 <= (R2 + 1.0) ** 2)).astype(np.uint8)
        _, tlab = cv2.connectedComponents(tin, connectivity=8)
        tc = set(np.unique(tlab[(r2 <= R * R) & (tin > 0)]).tolist()) - {0}

        def joined(p: np.ndarray) -> bool:
            px, py = int(round(p[0])) - x0, int(round(p[1])) - y0
            win = tlab[max(py - 1, 0):py + 2, max(px - 1, 0):px + 2]
            return bool(set(np.unique(win).tolist()) & tc)

        arms = {sid: np.array([p for p in a if joined(p)]).reshape(-1, 2)
                for sid, a in arms.items()}
    degree = max(len(j.ends), sum(len(a) for a in arms.values()))
    sk = skel[max(y0 - 1, 0):y1 + 1, max(x0 - 1, 0):x1 + 1]
    branch = branch_points(sk)[y0 - max(y0 - 1, 0):, x0 - max(x0 - 1, 0):][:y1 - y0, :x1 - x0]
    # the thesis's test: no branch pixel of the execution inside the disc. A thick crossing's
    # skeleton splits into two branch points a fraction of the line width apart, so the disc
    # is at least the executed half-width
    Rb = max(R, half_width)
    if degree >= 3 and not (branch & (r2 <= Rb * Rb)).any():
        return False
    if degree < 3 and not (skel[y0:y1, x0:x1] & (r2 <= R * R)).any():
        return False  # a corner (two ends) must at least be inked through the disc
    if not cfg.check_all_arms or degree < 2:
        return True
    inside = (executed[y0:y1, x0:x1] & (r2 <= (R2 + 1.0) ** 2)).astype(np.uint8)
    n, labels = cv2.connectedComponents(inside, connectivity=8)
    centre_labels = set(np.unique(labels[(r2 <= R * R) & (inside > 0)]).tolist()) - {0}
    if not centre_labels:
        return False
    for pts in arms.values():
        for p in pts:  # none: a stroke shorter than the disc
            px, py = int(round(p[0])) - x0, int(round(p[1])) - y0
            win = labels[max(py - 1, 0):py + 2, max(px - 1, 0):px + 2]
            if not (set(np.unique(win).tolist()) & centre_labels):
                return False
    return True


# --- stroke ends ------------------------------------------------------------------------------

def _junction_end_gap(executed: np.ndarray, stroke: Stroke, which: str, reach: float) -> float:
    """How far (px, along the stroke) this end's own ink stops short of the ink it should
    join: walking inward from the junction, the length of the first run without executed ink
    (0 when the ink is continuous, or when the end never leaves the other strokes' ink)."""
    inward = stroke.points if which == "start" else stroke.points[::-1]
    path, s = resample_polyline(inward, 0.5)
    keep = s <= reach
    path, s = path[keep], s[keep]
    if len(path) < 2:
        return 0.0
    on = sample_mask(executed, path)
    off = np.flatnonzero(~on)
    if len(off) == 0:
        return 0.0
    a = off[0]
    back = np.flatnonzero(on[a:])
    if len(back) == 0:
        return float(s[-1] - s[a])  # no ink of its own within reach
    return float(s[a + back[0]] - s[a])


_DENSE: LRU[tuple[np.ndarray, np.ndarray | None]] = LRU(4096)


def _resampled(points: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    p = resample_polyline(points, 0.5)[0]
    p.setflags(write=False)  # shared by every later assessment of the stroke
    return p, (np.r_[p.min(axis=0), p.max(axis=0)] if len(p) else None)


def _dense(plan: DrawingPlan) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
    """Every stroke resampled every 0.5 px and its bounding box (x0, y0, x1, y1), cached by
    its points: the plan's strokes are the same at every execution of an episode."""
    dense: dict[int, np.ndarray] = {}
    boxes: dict[int, np.ndarray] = {}
    for st in plan.strokes:
        hit = _DENSE.get_or_make(np.ascontiguousarray(st.points, float).tobytes(),
                                 lambda st=st: _resampled(st.points))
        dense[st.id] = hit[0]
        if hit[1] is not None:
            boxes[st.id] = hit[1]
    return dense, boxes


def _end_gap(target: np.ndarray, executed: np.ndarray, stroke: Stroke, which: str,
             max_reach: float,
             cache: LRU[tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] | None
             = None) -> float:
    """Arc length from the original's ink tip at this end to the first executed ink inward.
    ``cache`` (the target's) keeps the tip and the inward path between executions."""

    def make() -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
        e = stroke.start if which == "start" else stroke.end
        t = stroke.outward_tangent(which)
        ray = e[None] + np.arange(0.0, max_reach, 0.5)[:, None] * t[None]
        on = sample_mask(target, ray)
        # the tip: last target-ink sample of the first run along the outward ray
        k = int(np.argmin(on)) if not on.all() else len(on)
        tip = ray[max(k - 1, 0)]
        inward = stroke.points if which == "start" else stroke.points[::-1]
        path, s = resample_polyline(np.vstack([tip[None], inward]), 0.5)
        return mask_pixels(target.shape, path), s

    key = (np.ascontiguousarray(stroke.points, float).tobytes(), which, float(max_reach))
    (yi, xi, ok), s = make() if cache is None else cache.get_or_make(key, make)
    hit = np.nonzero(executed[yi, xi] & ok)[0]
    if len(hit) == 0:
        return float(s[-1]) if len(s) else 0.0
    return float(s[hit[0]])


# --- the assessment ---------------------------------------------------------------------------

def assess(target: np.ndarray, executed: np.ndarray, plan: DrawingPlan,
           config: AssessConfig | None = None) -> Assessment:
    """Compare the rectified execution with the original; both bool masks, reference frame."""
    cfg = config or AssessConfig()
    tg = np.asarray(target)
    ex = np.asarray(executed)
    if tg.ndim != 2 or ex.shape != tg.shape:
        raise InputError(f"assess: target and executed must be 2-D masks of one shape, got "
                         f"{tg.shape} and {ex.shape}")
    tg = tg.astype(bool, copy=False)
    ex = ex.astype(bool, copy=False)
    if tuple(plan.image_shape) != tg.shape:
        raise InputError(f"assess: plan.image_shape {tuple(plan.image_shape)} does not match the "
                         f"target mask {tg.shape}")
    info = _target_info(tg)
    inter = int(np.count_nonzero(tg & ex))
    n_ex = int(np.count_nonzero(ex))
    O_r = n_ex - inter
    R_o = info.n_ink - inter
    union = info.n_ink + n_ex - inter
    iou = inter / union if union else 1.0
    f1 = 2 * inter / (info.n_ink + n_ex) if (info.n_ink + n_ex) else 1.0
    ratio = (O_r + 1.0) / (R_o + 1.0)
    band = cfg.thickness_deadband * info.n_ink
    too_thin = ratio < cfg.thickness_threshold and R_o > band
    too_thick = ratio > cfg.thickness_upper and O_r > cfg.thick_min_excess * info.n_ink

    skel = _skeleton(ex) if n_ex else np.zeros_like(ex)
    width_px = _widths(ex, skel)
    half = 0.5 * max(width_px, info.width_px)
    dense, boxes = _dense(plan)
    connected = {j.id: _junction_connected(ex, skel, dense, j, cfg, half, tg, boxes)
                 for j in plan.junctions if j.kind == "junction"}

    reach = max(3.0 * info.width_px, 6.0)
    covered: dict[EndKey, bool] = {}
    gaps: dict[EndKey, float] = {}
    free = {(sid, e) for j in plan.junctions if j.kind == "free_end" for sid, e in j.ends}
    for s in plan.strokes:
        if s.closed:
            continue
        for which, node in (("start", s.start_node), ("end", s.end_node)):
            key = (s.id, which)
            if node is not None and key not in free:
                continue  # this end meets a junction: judged there
            g = _end_gap(tg, ex, s, which, reach, info.end_paths)
            gaps[key] = g if g > cfg.end_tolerance_px else 0.0
            covered[key] = g <= cfg.end_tolerance_px

    jreach = max(6.0 * info.width_px, 20.0)
    for j in plan.junctions:
        if j.kind != "junction":
            continue
        for sid, which in j.ends:
            st = plan.stroke_by_id(sid) if hasattr(plan, "stroke_by_id") else next(
                x for x in plan.strokes if x.id == sid)
            gaps[(sid, which)] = (0.0 if connected.get(j.id, True)
                                  else _junction_end_gap(ex, st, which, jreach))

    tol_px = max(cfg.tolerance_mm * float(plan.px_per_mm), 0.0)
    if info.dist is None:
        info.dist = _distance_to(tg)
    f1_tol = tolerant_f1(tg, ex, tol_px, info.dist)
    strokes: dict[int, StrokeMeasure] = {}
    ends: dict[EndKey, EndError] = {}
    if cfg.measure_strokes or cfg.acceptance == "faithful":
        strokes, ends = measure_strokes(tg, ex, plan, info.width_px,
                                        StrokeMeasureConfig(stations=cfg.stations))

    reasons = []
    if too_thin:
        reasons.append(f"too thin: O_r/R_o = {ratio:.3f} < {cfg.thickness_threshold}")
    if too_thick:
        reasons.append(f"too thick: O_r/R_o = {ratio:.3f} > {cfg.thickness_upper} and O_r = "
                       f"{O_r / max(info.n_ink, 1):.2f} of the original's ink > {cfg.thick_min_excess}")
    if iou < cfg.min_iou:
        reasons.append(f"IoU {iou:.3f} < {cfg.min_iou}")
    open_j = [jid for jid, ok in connected.items() if not ok]
    if open_j:
        reasons.append(f"{len(open_j)} of {len(connected)} junctions not connected: {open_j}")
    if cfg.require_ends_covered:
        open_e = [f"{k[0]}:{k[1]}" for k, ok in covered.items() if not ok]
        if open_e:
            reasons.append(f"{len(open_e)} stroke ends not covered: {open_e}")
    a = Assessment(O_r=O_r, R_o=R_o, iou=float(iou), f1=float(f1), thickness_ratio=float(ratio),
                   too_thin=bool(too_thin), too_thick=bool(too_thick), junction_connected=connected,
                   end_covered=covered, end_gap_px=gaps, width_px=width_px,
                   target_width_px=info.width_px, accepted=not reasons, reasons=reasons,
                   f1_tolerant=f1_tol, strokes=strokes, ends=ends)
    if strokes or cfg.acceptance == "faithful":
        a.faithful_reasons = faithful_check(a, plan, cfg)
        a.faithful = not a.faithful_reasons
    if cfg.acceptance == "faithful":
        a.accepted, a.reasons = a.faithful, list(a.faithful_reasons)
    return a


def _distance_to(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance (px) of every pixel to the nearest pixel of ``mask``."""
    if not mask.any():
        return np.full(mask.shape, np.inf, np.float32)
    return cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def tolerant_f1(target: np.ndarray, executed: np.ndarray, tol_px: float,
                target_dist: np.ndarray | None = None) -> float:
    """F1 where ink counts as matched within ``tol_px`` of the other's ink (the BSDS
    boundary F-measure's tolerance): precision = executed ink near target ink, recall =
    target ink near executed ink."""
    n_t, n_e = int(np.count_nonzero(target)), int(np.count_nonzero(executed))
    if n_t == 0 and n_e == 0:
        return 1.0
    if n_t == 0 or n_e == 0:
        return 0.0
    dt = _distance_to(target) if target_dist is None else target_dist
    de = _distance_to(executed)
    p = float(np.count_nonzero(dt[executed] <= tol_px + 1e-6)) / n_e
    r = float(np.count_nonzero(de[target] <= tol_px + 1e-6)) / n_t
    return 2 * p * r / (p + r) if p + r > 0 else 0.0


def faithful_check(a: Assessment, plan: DrawingPlan, cfg: AssessConfig) -> list[str]:
    """Why the execution does not look like the target (empty: it does): every junction
    connected, every free end reached and not overshot, every stroke inked along its length,
    as wide as its target and drawn on its centreline."""
    ppm = float(plan.px_per_mm)
    out: list[str] = []
    open_j = [jid for jid, ok in a.junction_connected.items() if not ok]
    if open_j:
        out.append(f"{len(open_j)} of {len(a.junction_connected)} junctions not connected")
    short = [f"{k[0]}:{k[1]}" for k, e in a.ends.items() if e.short_px > cfg.end_short_mm * ppm]
    if short:
        out.append(f"{len(short)} free ends short by more than {cfg.end_short_mm:g} mm: {short}")
    over = [f"{k[0]}:{k[1]}" for k, e in a.ends.items() if e.over_px > cfg.end_over_mm * ppm]
    if over:
        out.append(f"{len(over)} free ends overshot by more than {cfg.end_over_mm:g} mm: {over}")
    broken, wide, thin, off = [], [], [], []
    for sid, m in a.strokes.items():
        if not m.measured:
            continue
        if m.coverage < cfg.min_coverage:
            broken.append(sid)
            continue
        tol = width_tolerance_px(m.target_width_px, ppm, cfg)
        if m.width_px > m.target_width_px + tol:
            wide.append(sid)
        elif m.width_px < m.target_width_px - tol:
            thin.append(sid)
        if m.deviation_p95_px > centreline_limit_px(m.target_width_px, ppm, cfg):
            off.append(sid)
    for what, ids in ((f"broken (inked along less than {cfg.min_coverage:.0%} of their length)",
                       broken), ("too thin", thin), ("too wide", wide),
                      (f"off their centreline (95th percentile beyond {cfg.centreline_mm:g} mm "
                       "or a quarter of the width)", off)):
        if ids:
            out.append(f"{len(ids)} strokes {what}: {ids}")
    if a.iou < cfg.min_iou:
        out.append(f"IoU {a.iou:.3f} < {cfg.min_iou}")
    return out


def centreline_limit_px(target_width_px: float, px_per_mm: float, cfg: AssessConfig) -> float:
    """How far (px, 95th percentile) a stroke may be drawn from its target centreline."""
    return max(cfg.centreline_mm * px_per_mm, cfg.centreline_width_frac * target_width_px)


def width_tolerance_px(target_width_px: float, px_per_mm: float, cfg: AssessConfig) -> float:
    """How far (px) a stroke's median width may be from its target's."""
    return max(cfg.width_tolerance * target_width_px, cfg.width_tolerance_mm * px_per_mm)
