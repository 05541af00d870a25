"""Where the registration marks sit on the sheet, in the reference (target-image) frame.

The simulator draws/prints these marks and the vision code looks for them, so both read
this one description. The reference frame is the target image's pixel grid (x right,
y down); marks lie in the margin around the drawing, so their coordinates may be negative
or beyond the image size. Crosses are the robot's 9 registration crosses (thesis Fig 4.1b);
ArUco markers (``DICT_4X4_50``, ids 0..3 clockwise from top-left) are printed on the sheet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SheetLayout:
    """The sheet around a drawing of ``image_size`` = (width, height) px at ``px_per_mm``."""

    image_size: tuple[int, int]
    px_per_mm: float
    margin_mm: float = 25.0
    cross_arm_mm: float = 3.0
    cross_width_mm: float = 0.6
    cross_inset_mm: float = 4.0
    aruco_size_mm: float = 14.0
    aruco_inset_mm: float = 3.0
    aruco_dictionary: str = "DICT_4X4_50"
    use_crosses: bool = True
    use_aruco: bool = True
    # paper beyond the drawing (left, top, right, bottom, mm) when it differs from margin_mm on
    # some side: a plain A4 sheet with the drawing placed off-centre (sheet edges only)
    sheet_margins_mm: tuple[float, float, float, float] | None = None

    @property
    def margin_px(self) -> float:
        return self.margin_mm * self.px_per_mm

    def sheet_bounds_px(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the whole sheet in reference px."""
        w, h = self.image_size
        m = self.margin_px
        return (-m, -m, w + m, h + m)

    def cross_centres_px(self) -> np.ndarray:
        """(8, 2) centres of the registration crosses on a ring just outside the drawing.

        The thesis's 3 × 3 grid (Fig 4.1b) has its centre cross inside the drawing, where it
        would be counted as ink outside the original; the ring keeps the other eight.
        """
        w, h = self.image_size
        d = self.cross_inset_mm * self.px_per_mm
        xs = np.array([-d, w / 2.0, w + d])
        ys = np.array([-d, h / 2.0, h + d])
        gx, gy = np.meshgrid(xs, ys)
        pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
        return np.delete(pts, 4, axis=0)

    def aruco_corners_px(self) -> dict[int, np.ndarray]:
        """Marker id → (4, 2) corners (TL, TR, BR, BL, OpenCV order) in reference px."""
        x0, y0, x1, y1 = self.sheet_bounds_px()
        s = self.aruco_size_mm * self.px_per_mm
        e = self.aruco_inset_mm * self.px_per_mm
        origins = {0: (x0 + e, y0 + e), 1: (x1 - e - s, y0 + e),
                   2: (x1 - e - s, y1 - e - s), 3: (x0 + e, y1 - e - s)}
        out = {}
        for mid, (ox, oy) in origins.items():
            out[mid] = np.array([[ox, oy], [ox + s, oy], [ox + s, oy + s], [ox, oy + s]], float)
        return out

    def sheet_corners_px(self) -> np.ndarray:
        """(4, 2) corners of the sheet's physical edge: TL, TR, BR, BL, in reference px.

        Pixel centres are integers, so the drawing image covers [-0.5, w - 0.5]; the sheet
        extends ``margin_mm`` beyond that on every side, or ``sheet_margins_mm``.
        """
        w, h = self.image_size
        margins = self.sheet_margins_mm or (self.margin_mm,) * 4
        lft, top, rgt, bot = (v * self.px_per_mm + 0.5 for v in margins)
        return np.array([[-lft, -top], [w - 1 + rgt, -top], [w - 1 + rgt, h - 1 + bot],
                         [-lft, h - 1 + bot]])

    def image_corners_px(self) -> np.ndarray:
        """(4, 2) corners of the drawing image: TL, TR, BR, BL (the ``--corners`` order)."""
        w, h = self.image_size
        return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
