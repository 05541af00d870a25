"""Registration marks are detectable where the layout says; width measurement is in px."""

from __future__ import annotations

import cv2
import numpy as np

from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.marks import aruco_dictionary, render_marks
from robodraw_env.vision.width import median_width_px


def test_aruco_marks_land_where_the_layout_says():
    layout = SheetLayout((580, 580), 1 / 0.3)
    m = layout.margin_px
    A = np.array([[1.0, 0, m], [0, 1.0, m], [0, 0, 1]])
    side = int(580 + 2 * m)
    img = ((1 - render_marks(layout, (side, side), A)) * 255).astype(np.uint8)
    det = cv2.aruco.ArucoDetector(aruco_dictionary(layout.aruco_dictionary))
    corners, ids, _ = det.detectMarkers(img)
    assert ids is not None and sorted(ids.ravel()) == [0, 1, 2, 3]
    truth = layout.aruco_corners_px()
    for c, i in zip(corners, ids.ravel()):
        assert np.abs(c[0] - m - truth[int(i)]).max() < 1.5


def test_width_of_drawn_lines():
    widths = []
    for t in (3, 7, 11):
        img = np.zeros((80, 200), np.uint8)
        cv2.line(img, (20, 40), (180, 40), 1, t)
        true = int(img[:, 100].sum())
        widths.append(median_width_px(img.astype(bool)))
        assert abs(widths[-1] - true) <= 1.0
    assert widths == sorted(widths)
    assert median_width_px(np.zeros((5, 5), bool)) == 0.0


def test_no_registration_mark_lands_inside_the_drawing():
    """Marks inside the frame would count as executed ink outside the original."""
    layout = SheetLayout((400, 300), 1 / 0.3)
    m = layout.margin_px
    A = np.array([[1.0, 0, m], [0, 1.0, m], [0, 0, 1]])
    shape = (int(300 + 2 * m), int(400 + 2 * m))
    marks = render_marks(layout, shape, A)
    inside = marks[int(np.ceil(m)):int(m) + 300, int(np.ceil(m)):int(m) + 400]
    assert marks.sum() > 0 and inside.max() == 0.0
