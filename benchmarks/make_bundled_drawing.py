"""Regenerate the bundled drawings in ``robodraw_env/data/drawings`` (see its README).

A thesis-like line drawing (580 × 580 px = 17.4 × 17.4 cm at 0.3 mm/px, case 1 of the
thesis): uniform thin lines with crosses, T, Y and L junctions, curves and a closed loop.
Deterministic; run ``python benchmarks/make_bundled_drawing.py`` to rewrite the PNG.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

SIZE = 580
WIDTH = 5  # px ≈ 1.5 mm


def _curve(p0, p1, p2, n=40):
    t = np.linspace(0, 1, n)[:, None]
    p0, p1, p2 = map(np.asarray, (p0, p1, p2))
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2


def draw() -> np.ndarray:
    img = np.full((SIZE, SIZE), 255, np.uint8)
    lines = []
    # pavilion: roof (two slopes meeting at a ridge, eaves overhanging), pillars, floor
    lines.append(_curve((90, 230), (200, 215), (260, 150)))  # left roof slope
    lines.append(_curve((260, 150), (320, 215), (430, 230)))  # right roof slope
    lines.append(np.array([(120, 228), (400, 228)]))  # eave beam (T at slopes? crosses pillars)
    lines.append(np.array([(150, 200), (150, 380)]))  # left pillar, crosses eave beam
    lines.append(np.array([(370, 200), (370, 380)]))  # right pillar, crosses eave beam
    lines.append(np.array([(260, 150), (260, 228)]))  # king post: T onto the eave beam
    lines.append(np.array([(110, 380), (410, 380)]))  # floor: T with the pillars
    lines.append(np.array([(150, 300), (370, 300)]))  # railing: T at both pillars
    # window: closed loop
    t = np.linspace(0, 2 * np.pi, 80)
    lines.append(np.stack([260 + 38 * np.cos(t), 265 + 24 * np.sin(t)], 1))
    # mountains behind: long curves
    lines.append(_curve((20, 470), (130, 330), (250, 470), 60))
    lines.append(_curve((200, 470), (380, 300), (560, 470), 60))
    lines.append(np.array([(20, 470), (560, 470)]))  # ground line
    # tree on the right: trunk with Y branches
    lines.append(_curve((480, 470), (470, 380), (478, 300)))
    lines.append(_curve((478, 300), (440, 250), (430, 200)))
    lines.append(_curve((478, 300), (515, 250), (540, 205)))
    lines.append(_curve((474, 380), (510, 350), (540, 345)))
    # L corner: a signpost
    lines.append(np.array([(60, 470), (60, 520), (140, 520)]))
    # birds: small arcs
    lines.append(_curve((380, 80), (395, 65), (410, 80), 15))
    lines.append(_curve((410, 80), (425, 65), (440, 80), 15))
    for pts in lines:
        p = np.round(np.asarray(pts) * 16).astype(np.int32).reshape(-1, 1, 2)
        closed = bool(np.allclose(pts[0], pts[-1]))
        cv2.polylines(img, [p], closed, 0, WIDTH, cv2.LINE_AA, shift=4)
    return img


def kanji_pictures() -> dict[str, np.ndarray]:
    """親情 (two 290 px characters in a column) and 虎 (580 px), as 5 px lines."""
    from planners.ground_truth import kanji_drawing

    qinqing = np.vstack([kanji_drawing(c, 290, float(WIDTH)).gray for c in "親情"])
    return {"qinqing": qinqing, "tiger": kanji_drawing("虎", SIZE, float(WIDTH)).gray}


if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "robodraw_env/data/drawings"
    out.mkdir(parents=True, exist_ok=True)
    pictures = {"pavilion": draw(), **kanji_pictures()}
    for name, img in pictures.items():
        cv2.imwrite(str(out / f"{name}.png"), img)
        print(out / f"{name}.png")
