"""Ink deposition: sweep the oriented footprints along the tip path into a canvas.

The band a moving ellipse sweeps has, at each sample, the footprint's extent across the motion
(``swept_halfwidth``) on either side of the tip path. Each contact run is filled as one polygon
(left offset curve out, right offset curve back) with a single ``cv2.fillPoly`` call, and the
whole ellipse is stamped where the tip touches down and lifts off, so a 30-stroke drawing costs
about a hundred C calls instead of one per footprint. OpenCV fills the pixels on a polygon's
boundary too, so offsets are shrunk by half a canvas pixel to keep widths unbiased.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SHIFT = 4  # cv2 fixed-point sub-pixel bits
ONE = 1 << SHIFT


@dataclass(frozen=True)
class CanvasGeometry:
    """A canvas covering reference px [x0, x0 + w/scale) × [y0, y0 + h/scale)."""

    shape: tuple[int, int]  # (h, w) canvas px
    origin_ref: tuple[float, float]  # reference px at canvas (0, 0)
    scale: float  # canvas px per reference px

    def to_canvas(self, ref_px: np.ndarray) -> np.ndarray:
        """Canvas coordinates of reference px, pixel centres at integers in both and pixel
        edges mapped onto edges (the convention of INTER_AREA / INTER_LINEAR resizing)."""
        p = np.asarray(ref_px, float)
        return (p - np.asarray(self.origin_ref) + 0.5) * self.scale - 0.5


def runs(mask: np.ndarray, breaks: np.ndarray | None = None) -> list[tuple[int, int]]:
    """[start, stop) index ranges of consecutive True values; a True in ``breaks`` starts a
    new run (strokes laid end to end in one array)."""
    m = np.asarray(mask, bool)
    prev = np.concatenate([[False], m[:-1]])
    nxt = np.concatenate([m[1:], [False]])
    if breaks is not None:
        b = np.asarray(breaks, bool)
        prev = prev & ~b
        nxt = nxt & ~np.concatenate([b[1:], [False]])
    starts = np.flatnonzero(m & ~prev)
    stops = np.flatnonzero(m & ~nxt) + 1
    return list(zip(starts.tolist(), stops.tolist()))


def ellipse_params(S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Semi-major, semi-minor and major-axis angle (deg) of 2×2 shape matrices (closed form)."""
    a, b, c = S[:, 0, 0], S[:, 0, 1], S[:, 1, 1]
    mean = (a + c) / 2.0
    rad = np.sqrt(((a - c) / 2.0) ** 2 + b ** 2)
    major = np.sqrt(np.maximum(mean + rad, 0.0))
    minor = np.sqrt(np.maximum(mean - rad, 0.0))
    ang = 0.5 * np.degrees(np.arctan2(2.0 * b, a - c))
    return major, minor, ang


def deposit(canvas: np.ndarray, geom: CanvasGeometry, tip_ref: np.ndarray,
            halfwidth_ref: np.ndarray, direction: np.ndarray, shapes_ref: np.ndarray,
            breaks: np.ndarray | None = None) -> int:
    """Draw strokes' ink (value 1) into ``canvas`` (float32, ``geom.shape``); returns the
    number of contact runs drawn.

    ``tip_ref`` (N, 2) tip paths and ``halfwidth_ref`` (N,) swept half-widths in reference px
    (0 where the tip is off the paper), several strokes laid end to end with ``breaks`` True at
    each stroke's first sample; ``direction`` (N, 2) unit motion directions; ``shapes_ref``
    (N, 2, 2) footprint shape matrices in reference px², stamped whole at the first and last
    sample of every contact run.
    """
    q = geom.to_canvas(tip_ref)
    r = np.asarray(halfwidth_ref, float) * geom.scale
    nrm = np.stack([-direction[:, 1], direction[:, 0]], axis=1)
    off = nrm * np.maximum(r - 0.5, 0.0)[:, None]
    qi = np.round(q * ONE).astype(np.int64)
    left = np.round((q + off) * ONE).astype(np.int32)
    right = np.round((q - off) * ONE).astype(np.int32)
    rr = runs(r > 0, breaks)
    if not rr:
        return 0
    ends = np.array(rr)
    cap_idx = np.concatenate([ends[:, 0], ends[:, 1] - 1])
    a, b, ang = ellipse_params(shapes_ref[cap_idx])
    a = np.round(np.maximum(a * geom.scale - 0.5, 0.0) * ONE).astype(np.int64)
    b = np.round(np.maximum(b * geom.scale - 0.5, 0.0) * ONE).astype(np.int64)
    for k, i in enumerate(cap_idx.tolist()):
        cv2.ellipse(canvas, (int(qi[i, 0]), int(qi[i, 1])), (int(a[k]), int(b[k])),
                    float(ang[k]), 0.0, 360.0, 1.0, -1, cv2.LINE_8, SHIFT)
    for s, e in rr:
        if e - s >= 2:
            cv2.fillPoly(canvas, [np.vstack([left[s:e], right[s:e][::-1]])], 1.0,
                         cv2.LINE_8, SHIFT)
    return len(rr)


def downsample(canvas: np.ndarray, factor: int) -> np.ndarray:
    """Area-average a supersampled canvas by an integer ``factor`` (anti-aliased coverage)."""
    if factor == 1:
        return canvas
    h, w = canvas.shape
    return cv2.resize(canvas, (w // factor, h // factor), interpolation=cv2.INTER_AREA)
