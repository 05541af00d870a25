"""A straight-down picture of a sheet (marks + optional ink) in the reference frame.

Used where no camera frame exists (the camera failed), so the env still gets an image in
which the marks are found (the execution is reported aborted anyway), and by tests as a
synthetic, straight-down camera frame.
"""

from __future__ import annotations

import cv2
import numpy as np

from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.marks import render_marks


def render_sheet(layout: SheetLayout, ink: np.ndarray | None = None) -> np.ndarray:
    """RGB uint8 of the whole sheet at reference resolution; ``ink`` (bool/float, the drawing's
    shape) is placed at the drawing's position. The reference → picture map is a shift by the
    margin."""
    x0, y0, x1, y1 = layout.sheet_bounds_px()
    w, h = int(np.ceil(x1 - x0)), int(np.ceil(y1 - y0))
    T = np.array([[1.0, 0.0, -x0], [0.0, 1.0, -y0], [0.0, 0.0, 1.0]])
    cover = render_marks(layout, (h, w), T)
    if ink is not None:
        ink_f = np.asarray(ink, np.float32)
        placed = cv2.warpAffine(ink_f, T[:2], (w, h), flags=cv2.INTER_LINEAR, borderValue=0.0)
        cover = np.maximum(cover, placed)
    grey = np.clip(245.0 - 225.0 * cover, 0, 255).astype(np.uint8)
    return cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB)


def sheet_offset(layout: SheetLayout) -> np.ndarray:
    """Homography picture → reference px of :func:`render_sheet`'s output."""
    x0, y0, _, _ = layout.sheet_bounds_px()
    return np.array([[1.0, 0.0, x0], [0.0, 1.0, y0], [0.0, 0.0, 1.0]])
