"""Stroke width from a binary ink image: twice the distance transform along the skeleton.

Used for the width-vs-z calibration (thesis Fig 4.13–4.14) and by the proportional corrector.
"""

from __future__ import annotations

import cv2
import numpy as np
from skimage.morphology import skeletonize


def stroke_widths_px(mask: np.ndarray) -> np.ndarray:
    """Local widths (px) sampled at every skeleton pixel of ``mask`` (True = ink)."""
    m = np.asarray(mask).astype(np.uint8)
    if not m.any():
        return np.zeros(0)
    dist = cv2.distanceTransform(np.pad(m, 1), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    skel = skeletonize(m.astype(bool))
    # distance to the nearest background pixel centre: the half-width plus half a pixel
    return 2.0 * dist[skel] - 1.0


def median_width_px(mask: np.ndarray) -> float:
    """Median stroke width (px); 0 for an empty mask."""
    w = stroke_widths_px(mask)
    return float(np.median(w)) if w.size else 0.0
