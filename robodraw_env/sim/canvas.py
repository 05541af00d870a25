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

    supersample: int = 1  # canvas px per output px (the canvas is area-averaged down)

    def to_canvas(self, ref_px: np.ndarray) -> np.ndarray:
        """Canvas coordinates (pixel centres at integers) of reference px; the centre of
        output pixel J is the mean of its ``supersample`` canvas pixels' centres."""
        p = np.asarray(ref_px, float)
        return (p - np.asarray(self.origin_ref)) * self.scale + (self.supersample - 1) / 2.0


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index ranges of consecutive True values."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(d[::2].tolist(), d[1::2].tolist()))


def deposit(canvas: np.ndarray, geom: CanvasGeometry, tip_ref: np.ndarray,
            halfwidth_ref: np.ndarray, direction: np.ndarray,
            caps: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
    """Draw one stroke's ink (value 1) into ``canvas`` (float32, ``geom.shape``).

    ``tip_ref`` (N, 2) tip path and ``halfwidth_ref`` (N,) swept half-widths in reference px
    (0 where the tip is off the paper); ``direction`` (N, 2) unit motion directions;
    ``caps`` = (semi-major, semi-minor in reference px, angle_deg) per sample, stamped at the
    first and last sample of every contact run.
    """
    q = geom.to_canvas(tip_ref)
    r = np.asarray(halfwidth_ref, float) * geom.scale
    a, b, ang = caps
    a = np.maximum(a * geom.scale - 0.5, 0.0)
    b = np.maximum(b * geom.scale - 0.5, 0.0)
    nrm = np.stack([-direction[:, 1], direction[:, 0]], axis=1)
    off = nrm * np.maximum(r - 0.5, 0.0)[:, None]
    for s, e in runs(r > 0):
        for i in {s, e - 1}:
            cv2.ellipse(canvas, (int(round(q[i, 0] * ONE)), int(round(q[i, 1] * ONE))),
                        (int(round(a[i] * ONE)), int(round(b[i] * ONE))),
                        float(ang[i]), 0.0, 360.0, 1.0, -1, cv2.LINE_8, SHIFT)
        if e - s < 2:
            continue
        left = q[s:e] + off[s:e]
        right = q[s:e] - off[s:e]
        poly = np.round(np.vstack([left, right[::-1]]) * ONE).astype(np.int32)
        cv2.fillPoly(canvas, [poly], 1.0, cv2.LINE_8, SHIFT)


def downsample(canvas: np.ndarray, factor: int) -> np.ndarray:
    """Area-average a supersampled canvas by an integer ``factor`` (anti-aliased coverage)."""
    if factor == 1:
        return canvas
    h, w = canvas.shape
    return cv2.resize(canvas, (w // factor, h // factor), interpolation=cv2.INTER_AREA)
