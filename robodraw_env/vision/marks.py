"""Rendering of the registration marks (crosses, ArUco) of a :class:`SheetLayout`.

The simulator prints these on its sheet and the vision tests draw them into synthetic views,
so both use this one renderer. Output is ink coverage in [0, 1] (1 = black).
"""

from __future__ import annotations

import cv2
import numpy as np

from robodraw_env.vision.layout import SheetLayout


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The OpenCV predefined dictionary called ``name`` (e.g. ``"DICT_4X4_50"``)."""
    try:
        return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    except AttributeError:
        raise ValueError(f"unknown ArUco dictionary {name!r}") from None


def render_marks(layout: SheetLayout, canvas_shape: tuple[int, int],
                 ref_to_canvas: np.ndarray) -> np.ndarray:
    """Ink coverage (float32, ``canvas_shape``) of the layout's marks.

    ``ref_to_canvas`` is a 3×3 *affine* matrix (scale + offset, no rotation) taking reference
    px to canvas px: the sheet canvas is the reference frame, resampled and shifted.
    """
    A = np.asarray(ref_to_canvas, float)
    if abs(A[0, 1]) > 1e-9 or abs(A[1, 0]) > 1e-9 or np.any(np.abs(A[2] - [0, 0, 1]) > 1e-9):
        raise ValueError("ref_to_canvas must be an axis-aligned scale + offset")
    sx, sy = A[0, 0], A[1, 1]
    canvas = np.zeros(canvas_shape, np.float32)

    def to_canvas(p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(p, float))
        return np.stack([p[:, 0] * sx + A[0, 2], p[:, 1] * sy + A[1, 2]], axis=1)

    if layout.use_crosses:
        arm = layout.cross_arm_mm * layout.px_per_mm
        thick = max(1, round(layout.cross_width_mm * layout.px_per_mm * sx))
        for c in layout.cross_centres_px():
            for d in (np.array([arm, 0.0]), np.array([0.0, arm])):
                a, b = to_canvas(c - d)[0], to_canvas(c + d)[0]
                cv2.line(canvas, (int(round(a[0] * 16)), int(round(a[1] * 16))),
                         (int(round(b[0] * 16)), int(round(b[1] * 16))), 1.0, thick,
                         cv2.LINE_AA, shift=4)
    if layout.use_aruco:
        dictionary = aruco_dictionary(layout.aruco_dictionary)
        for mid, corners in layout.aruco_corners_px().items():
            c = to_canvas(corners)
            x0, y0 = c[0]
            size = c[2] - c[0]
            side = int(round(min(size)))
            if side < 8:
                continue  # too small to print legibly at this canvas resolution
            marker = cv2.aruco.generateImageMarker(dictionary, mid, 6 * 8)
            patch = cv2.resize(marker, (side, side), interpolation=cv2.INTER_NEAREST)
            ix, iy = int(round(x0)), int(round(y0))
            h, w = canvas_shape
            xa, ya, xb, yb = max(ix, 0), max(iy, 0), min(ix + side, w), min(iy + side, h)
            if xa >= xb or ya >= yb:
                continue
            sub = 1.0 - patch[ya - iy:yb - iy, xa - ix:xb - ix].astype(np.float32) / 255.0
            canvas[ya:yb, xa:xb] = np.maximum(canvas[ya:yb, xa:xb], sub)
    return canvas
