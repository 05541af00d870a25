"""Per-point pressure from the ink's width along a fixed trajectory.

The GA's pressure is linear between a few pressure points; along a found trajectory the
stroke's own width (the distance transform) says what every point needs. The GA's pressure
polish and the skeleton walk share the one search here, so both pick widths the same way.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from planners.brush_templates import BrushLibrary, fill_stamps
from planners.stroke_result import iou


def best_width_offset(mask: np.ndarray, lib: BrushLibrary, pts: np.ndarray, ang: np.ndarray,
                      half_width: np.ndarray, best: tuple[float, Any, Any] = (-1.0, None, None)
                      ) -> tuple[float, Any, Any]:
    """(IoU, pressures, ink) of the footprint as wide as the ink (2 × ``half_width`` per point)
    plus the one width offset in ±2 px (the templates' outline and size steps) that paints
    ``mask`` best; ``best`` is kept unless an offset beats it."""
    for off in np.arange(-2.0, 2.01, 0.5):
        p = lib.pressure_for_width(np.maximum(2.0 * half_width + off, 1.0))
        k = fill_stamps(np.zeros(mask.shape, np.uint8), lib.polygons(pts, ang, p)).astype(bool)
        score = iou(k, mask)
        if score > best[0]:
            best = (score, p, k)
    return best


def polish_pressure(mask: np.ndarray, lib: BrushLibrary, pts: np.ndarray, ang: np.ndarray,
                    pres: np.ndarray, ink: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-point pressure along the found trajectory: the footprint as wide as the ink at each
    point (2 × distance, plus the one offset of ±2 px that paints best), kept only where it
    paints the stroke better than the pressure points' interpolation."""
    padded = np.pad(mask.astype(np.uint8), 1)
    dist = cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    xi = np.clip(np.rint(pts[:, 0]).astype(int), 0, mask.shape[1] - 1)
    yi = np.clip(np.rint(pts[:, 1]).astype(int), 0, mask.shape[0] - 1)
    _, p, k = best_width_offset(mask, lib, pts, ang, dist[yi, xi], (iou(ink, mask), pres, ink))
    return p, k
