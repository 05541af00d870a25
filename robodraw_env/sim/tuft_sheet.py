"""The tuft's calibration sheet: what a brush shows of itself on one sheet of paper.

Thesis Fig 4.14 calibrates width vs z from straight strokes; the tuft (§5.1) has more to
tell, and each feature on this sheet is there for one parameter group:

- per depth, a horizontal stroke **left → right** and one **right → left**: the width law
  (tip width, growth with depth), the end offset (friction against stiffness, Fig 5.3), and
  the ink's lateral shift (the lean of the pressed hairs; two directions separate the lean
  from the drag);
- per depth, a **vertical** stroke (top → bottom): the other component of the lean;
- per depth, a **semicircle** (radius 5 mm): the lag in a bend (the chain cutting inside it,
  damping and drag against stiffness).

Measurements are made in the reference frame of the sheet (``px_per_mm`` finer than a
drawing's) from an ink mask: the sim's ink, or a rectified photo. :func:`check_capture`
refuses a photo that cannot be measured — cut off, blurred, without ink — with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_core.errors import InputError

#: the depths of the sheet (mm): from a light touch to a full press (case 1's range)
SHEET_Z = (-0.3, -0.6, -0.9, -1.2, -1.5, -1.8, -2.1)
KINDS = ("right", "left", "down", "arc")


@dataclass(frozen=True)
class TuftSheet:
    """The layout: ``z_mm`` depths, strokes of ``length_mm``, arcs of ``arc_radius_mm``.

    Compact (about 13 × 7 cm inside the marks) so that a 768 × 576 camera framing the whole
    sheet still resolves ~4 px/mm."""

    z_mm: tuple[float, ...] = SHEET_Z
    length_mm: float = 26.0
    vertical_mm: float = 22.0
    arc_radius_mm: float = 4.0
    spacing_mm: float = 7.0
    column_mm: float = 6.5
    arcs_per_row: int = 4
    border_mm: float = 10.0
    px_per_mm: float = 8.0

    def __post_init__(self) -> None:
        if len(self.z_mm) < 3:
            raise InputError(f"tuft sheet: at least 3 depths are needed, got {len(self.z_mm)}")


@dataclass(frozen=True)
class Feature:
    """One stroke of the sheet: its kind, depth, stroke id and the box (mm) it is measured in."""

    kind: str
    z_mm: float
    stroke_id: int
    box_mm: tuple[float, float, float, float]  # x0, y0, x1, y1
    start_mm: tuple[float, float]
    end_mm: tuple[float, float]
    centre_mm: tuple[float, float] = (0.0, 0.0)  # arcs


@dataclass
class SheetMeasures:
    """Per feature kind, per depth: width (mm), end offset (mm, + = ink stops short of the
    end), lateral shift (mm, + = towards +y for horizontal strokes, +x for vertical ones),
    arc inset (mm, + = ink inside the commanded radius) and coverage (fraction inked)."""

    z_mm: list[float]
    width: dict[str, list[float]] = field(default_factory=dict)
    end_offset: dict[str, list[float]] = field(default_factory=dict)
    lateral: dict[str, list[float]] = field(default_factory=dict)
    arc_inset: list[float] = field(default_factory=list)
    coverage: dict[str, list[float]] = field(default_factory=dict)

    def vector(self) -> dict[str, np.ndarray]:
        """The measured quantities a fit compares, by name (NaN: not measurable)."""
        out: dict[str, np.ndarray] = {}
        for k in ("right", "left", "down", "arc"):
            out[f"width.{k}"] = np.asarray(self.width[k], float)
        for k in ("right", "left", "down"):
            out[f"end_offset.{k}"] = np.asarray(self.end_offset[k], float)
            out[f"lateral.{k}"] = np.asarray(self.lateral[k], float)
        out["arc_inset"] = np.asarray(self.arc_inset, float)
        return out

    def to_dict(self) -> dict[str, Any]:
        def r(v: Any) -> Any:
            if isinstance(v, dict):
                return {k: r(x) for k, x in v.items()}
            return [None if not np.isfinite(x) else round(float(x), 4) for x in v]

        return {"z_mm": list(self.z_mm), "width_mm": r(self.width),
                "end_offset_mm": r(self.end_offset), "lateral_mm": r(self.lateral),
                "arc_inset_mm": r(self.arc_inset), "coverage": r(self.coverage)}


def features(sheet: TuftSheet) -> tuple[list[Feature], tuple[float, float]]:
    """The sheet's strokes (in drawing order) and its size (w, h) in mm.

    Left block: per depth a row with a → and a ← stroke; right block: the verticals side by
    side, the arcs in rows below them."""
    b, s, L = sheet.border_mm, sheet.spacing_mm, sheet.length_mm
    feats: list[Feature] = []
    half = 0.45 * s
    for i, z in enumerate(sheet.z_mm):
        y = b + i * s
        x0, x1 = b, b + L
        feats.append(Feature("right", z, len(feats), (x0 - 2, y - half, x1 + 3, y + half),
                             (x0, y), (x1, y)))
        x0, x1 = b + L + 8.0, b + 2 * L + 8.0
        feats.append(Feature("left", z, len(feats), (x0 - 3, y - half, x1 + 2, y + half),
                             (x1, y), (x0, y)))
    right0 = b + 2 * L + 18.0
    c = sheet.column_mm
    for i, z in enumerate(sheet.z_mm):
        x = right0 + i * c
        feats.append(Feature("down", z, len(feats),
                             (x - 0.45 * c, b - 2, x + 0.45 * c, b + sheet.vertical_mm + 3),
                             (x, b), (x, b + sheet.vertical_mm)))
    r = sheet.arc_radius_mm
    dx, dy = 2 * r + 3.0, r + 8.0
    top = b + sheet.vertical_mm + 6.0 + r
    for i, z in enumerate(sheet.z_mm):
        cx = right0 + r + (i % sheet.arcs_per_row) * dx
        cy = top + (i // sheet.arcs_per_row) * dy
        feats.append(Feature("arc", z, len(feats), (cx - r - 3, cy - r - 3, cx + r + 3, cy + 3),
                             (cx - r, cy), (cx + r, cy), (cx, cy)))
    n = len(sheet.z_mm)
    rows = -(-n // sheet.arcs_per_row)
    width = max(right0 + (n - 1) * c + 3, right0 + min(n, sheet.arcs_per_row) * dx) + b
    height = max(b + (n - 1) * s + half, top + (rows - 1) * dy + 3) + b
    return feats, (float(width), float(height))


def sheet_plan(sheet: TuftSheet) -> DrawingPlan:
    """The sheet as a plan (points every 0.5 mm, each stroke at its depth)."""
    feats, (w_mm, h_mm) = features(sheet)
    ppm = sheet.px_per_mm
    strokes = []
    for f in feats:
        if f.kind == "arc":
            r = sheet.arc_radius_mm
            n = int(np.pi * r * 2) + 1
            a = np.linspace(np.pi, 2 * np.pi, n)  # over the top, left to right (y down)
            pts = np.stack([f.centre_mm[0] + r * np.cos(a), f.centre_mm[1] + r * np.sin(a)], 1)
        else:
            length = float(np.hypot(f.end_mm[0] - f.start_mm[0], f.end_mm[1] - f.start_mm[1]))
            t = np.linspace(0.0, 1.0, int(length * 2) + 1)[:, None]
            pts = np.asarray(f.start_mm) + t * (np.asarray(f.end_mm) - np.asarray(f.start_mm))
        strokes.append(Stroke(f.stroke_id, pts * ppm, z_mm=float(f.z_mm)))
    shape = (int(round(h_mm * ppm)), int(round(w_mm * ppm)))
    return DrawingPlan(shape, ppm, strokes, source="tuft calibration sheet")


def _box(mask: np.ndarray, box_mm: tuple[float, float, float, float], ppm: float
         ) -> tuple[np.ndarray, int, int]:
    x0, y0, x1, y1 = (int(round(v * ppm)) for v in box_mm)
    x0, y0 = max(x0, 0), max(y0, 0)
    return mask[y0:y1 + 1, x0:x1 + 1], x0, y0


def soft_ink(rectified: np.ndarray, mask: np.ndarray, px_per_mm: float) -> np.ndarray:
    """Ink coverage in [0, 1] from a rectified photo: how dark each pixel is between the
    local paper and the ink's own grey. Blur spreads an edge but keeps this sum, so widths
    measured from it are sub-pixel and do not grow with the camera's blur as a threshold's do;
    only pixels near the thresholded ink count (paper texture is not ink)."""
    g = rectified.astype(np.float32)
    k = int(6 * px_per_mm) | 1
    bg = cv2.GaussianBlur(cv2.dilate(g, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))),
                          (0, 0), 1.5 * px_per_mm)
    core = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    dark = float(np.median(g[core])) if core.sum() > 20 else float(np.percentile(g, 1))
    cov = np.clip((bg - g) / np.maximum(bg - dark, 1.0), 0.0, 1.0)
    near = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    return np.where(near, cov, 0.0).astype(np.float32)


def measure(mask: np.ndarray, sheet: TuftSheet) -> SheetMeasures:
    """Measure every feature of the sheet in ``mask`` (ink coverage in [0, 1], or bool ink,
    in the sheet's reference frame)."""
    mask = np.asarray(mask, np.float32)
    feats, _ = features(sheet)
    ppm = sheet.px_per_mm
    m = SheetMeasures(list(sheet.z_mm))
    for k in KINDS:
        m.width[k], m.coverage[k] = [], []
        if k != "arc":
            m.end_offset[k], m.lateral[k] = [], []
    for f in feats:
        band, bx, by = _box(mask, f.box_mm, ppm)
        if f.kind == "arc":
            w, inset, cover = _measure_arc(band, bx, by, f, sheet)
            m.width["arc"].append(w)
            m.arc_inset.append(inset)
            m.coverage["arc"].append(cover)
            continue
        vertical = f.kind == "down"
        b = band.T if vertical else band  # rows across the stroke, columns along it
        along0 = by if vertical else bx
        across0 = bx if vertical else by
        a_start = (f.start_mm[1] if vertical else f.start_mm[0]) * ppm - along0
        a_end = (f.end_mm[1] if vertical else f.end_mm[0]) * ppm - along0
        across_c = (f.start_mm[0] if vertical else f.start_mm[1]) * ppm - across0
        cols = b.sum(axis=0).astype(float)
        lo, hi = sorted((a_start, a_end))
        mid = slice(int(lo + 0.3 * (hi - lo)), int(lo + 0.7 * (hi - lo)))
        m.width[f.kind].append(float(np.mean(cols[mid])) / ppm)
        rows = np.arange(b.shape[0])[:, None]
        ink = b[:, mid]
        tot = ink.sum()
        m.lateral[f.kind].append(float((rows * ink).sum() / tot - across_c) / ppm if tot
                                 else float("nan"))
        m.end_offset[f.kind].append(_end_offset(cols, a_start, a_end, ppm))
        c0, c1 = int(lo + 0.15 * (hi - lo)), int(lo + 0.8 * (hi - lo))
        m.coverage[f.kind].append(float(np.mean(cols[c0:c1] > 0)))
    return m


def _end_offset(cols: np.ndarray, a_start: float, a_end: float, ppm: float) -> float:
    """How far (mm) the ink stops short of the commanded end, sub-pixel: from 4 mm before
    the end on, each column counts by the share of the local full width it holds (a rounded
    end and the pixel grid do not quantise the offset); NaN without ink there."""
    forward = a_end > a_start
    c = cols if forward else cols[::-1]
    end = a_end if forward else len(cols) - 1 - a_end
    ref = int(round(end - 4.0 * ppm))
    full = float(np.median(c[max(ref - int(2 * ppm), 0):ref])) if ref > 0 else 0.0
    if full <= 0:
        inked = np.flatnonzero(c > 0)
        return float(end - inked[-1] - 0.5) / ppm if len(inked) else float("nan")
    run = float(np.minimum(c[ref:] / full, 1.0).sum())
    return float(end + 0.5 - (ref + run)) / ppm


def _measure_arc(band: np.ndarray, bx: int, by: int, f: Feature, sheet: TuftSheet
                 ) -> tuple[float, float, float]:
    """An arc's width (ink area / arc length), its inset (commanded radius − the ink's mean
    radius) and coverage, over its middle (30°–150° of the semicircle)."""
    ppm = sheet.px_per_mm
    ys, xs = np.nonzero(band)
    wt = band[ys, xs].astype(float)
    cx, cy = f.centre_mm[0] * ppm - bx, f.centre_mm[1] * ppm - by
    dx, dy = xs - cx, ys - cy
    ang = np.degrees(np.arctan2(-dy, dx))  # 180 at the left end, 90 on top, 0 at the right
    rad = np.hypot(dx, dy) / ppm
    sel = (ang >= 30) & (ang <= 150) & (rad > 0.5 * sheet.arc_radius_mm)
    r = sheet.arc_radius_mm
    if not sel.any() or wt[sel].sum() <= 0:
        return 0.0, float("nan"), 0.0
    area = wt[sel].sum() / ppm ** 2
    width = float(area / (r * np.radians(120)))
    inset = float(r - np.average(rad[sel], weights=wt[sel]))
    bins = np.histogram(ang[sel], bins=24, range=(30, 150), weights=wt[sel])[0]
    return width, inset, float(np.mean(bins > 0.5 * np.median(bins)))


def check_capture(captured: np.ndarray, rectified: np.ndarray, valid: np.ndarray,
                  plan: DrawingPlan, sheet: TuftSheet, mask: np.ndarray) -> list[str]:
    """Why a photo of the sheet cannot be fitted (empty: it can): part of the sheet is
    outside the picture, the picture is blurred, or the strokes have no ink."""
    reasons: list[str] = []
    feats, _ = features(sheet)
    ppm = sheet.px_per_mm
    outside = []
    for f in feats:
        v, _, _ = _box(valid, f.box_mm, ppm)
        if v.size == 0 or v.mean() < 0.98:
            outside.append(f.stroke_id)
    if outside:
        reasons.append(f"cut off: {len(outside)} of {len(feats)} test strokes are (partly) "
                       "outside the picture; photograph the whole sheet")
    inked = [f for f in feats if _box(mask, f.box_mm, ppm)[0].sum() > 4 * ppm]
    if len(inked) < 0.5 * len(feats):
        reasons.append(f"no ink: only {len(inked)} of {len(feats)} test strokes show ink")
    sharp = edge_sharpness(rectified, mask & valid)
    if np.isfinite(sharp) and sharp < BLUR_LIMIT:
        reasons.append(f"blurred: ink edges rise over {1 / max(sharp, 1e-6):.1f} px of the "
                       f"sheet (at most {1 / BLUR_LIMIT:.1f} px at {ppm:g} px/mm can be measured)")
    return reasons


#: the sharpest ink edge, as the fraction of the paper–ink contrast crossed per reference
#: pixel, below which a photo is too blurred to measure widths to a tenth of a millimetre
BLUR_LIMIT = 0.12


def edge_sharpness(grey: np.ndarray, mask: np.ndarray) -> float:
    """The 90th percentile of the grey gradient at ink edges, over the paper–ink contrast."""
    if mask.sum() < 50:
        return float("nan")
    g = grey.astype(np.float32)
    edge = mask ^ cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    ring = cv2.dilate(mask.astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool) & ~mask
    if not ring.any() or not edge.any():
        return float("nan")
    contrast = float(np.median(g[ring]) - np.median(g[mask]))
    if contrast <= 1.0:
        return 0.0
    gx = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3) / 8.0
    gy = cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3) / 8.0
    grad = np.hypot(gx, gy)
    near = cv2.dilate(edge.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    return float(np.percentile(grad[near], 90) / contrast)
