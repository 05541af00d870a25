"""Regenerate the bundled drawings in ``robodraw_env/data/drawings`` (see its README).

The thesis's three case studies at the thesis's physical sizes and pixel scales (§5.3):

* case 1, ``pavilion.png``: a thesis-like line drawing, 580 × 580 px = 17.4 × 17.4 cm at
  0.3 mm/px (Fig 4.2 is 580 px for 17.4 cm): crosses, T, Y and L junctions, curves, a loop;
* case 2, ``qinqing.png``: 親情 in a column, the thesis's 274 × 679 px reference rectangle
  (its four vertices (10,10)–(284,689)) for 3.29 × 8.15 cm, i.e. 0.12 mm/px, with the
  thesis's 10 px margin: 294 × 699 px (Fig 3.19);
* case 3, ``tiger.png``: 虎 spread over the thesis's 967 × 464 px rectangle ((10,10)–(977,474))
  for 16.4 × 7.89 cm, 0.17 mm/px: 987 × 484 px (Fig 3.18, a landscape character painting).

Line widths. The thesis's figures are not reproduced in its text, so the widths come from its
numbers: the thickness criterion is a ratio of executed to original ink, met at the depth
where the brush's line reaches a given share of the original's width, so the cases' widths
stand in the ratio of the brush's width at their accepted depths. Fig 4.14 gives ≈1.2 mm at
z = −0.9 and ≈2.1 mm at −1.8 mm (linear: 1.5 mm at −1.2 mm); case 1 keeps the pavilion's
1.5 mm (5 px), so case 2 (accepted at −1.2 mm) is 1.5 × 1.5 / 2.1 = 1.07 mm = 9 px at
0.12 mm/px and case 3 (accepted at −0.9 mm) 1.5 × 1.2 / 2.1 = 0.86 mm = 5 px at 0.17 mm/px.

Deterministic; run ``python benchmarks/make_bundled_drawing.py`` to rewrite the PNGs.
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


MARGIN = 10  # px: the thesis's reference vertices sit 10 px in from the picture's corner
CASE2_BOX, CASE2_WIDTH = (274, 679), 9  # px at 0.12 mm/px (module docstring)
CASE3_BOX, CASE3_WIDTH = (967, 464), 5  # px at 0.17 mm/px


def _char_in_box(char: str, x0: float, y0: float, w: float, h: float,
                 inset: float = 0.04) -> list[np.ndarray]:
    """A KanjiVG character's centrelines stretched to fill the box (less ``inset`` a side):
    seal script is taller than wide, the tiger painting twice as wide as tall."""
    from planners.ground_truth import densify, kanji_strokes

    out = []
    for s in kanji_strokes(char, 1000, margin=0.0):
        p = s / 1000.0
        out.append(densify(np.stack([x0 + w * (inset + (1 - 2 * inset) * p[:, 0]),
                                     y0 + h * (inset + (1 - 2 * inset) * p[:, 1])], axis=1)))
    return out


def _case_picture(chars: str, box: tuple[int, int], width: int) -> np.ndarray:
    from planners.ground_truth import render, snap_touching_ends

    bw, bh = box
    ch = bh / len(chars)  # characters in a column
    strokes = [s for i, c in enumerate(chars)
               for s in _char_in_box(c, MARGIN, MARGIN + i * ch, bw, ch)]
    strokes = snap_touching_ends(strokes, float(width))
    return render(strokes, (bh + 2 * MARGIN, bw + 2 * MARGIN), float(width))


def kanji_pictures() -> dict[str, np.ndarray]:
    """親情 (case 2) and 虎 (case 3) at the thesis's pixel sizes, as uniform lines."""
    return {"qinqing": _case_picture("親情", CASE2_BOX, CASE2_WIDTH),
            "tiger": _case_picture("虎", CASE3_BOX, CASE3_WIDTH)}


if __name__ == "__main__":
    out = Path(__file__).resolve().parents[1] / "robodraw_env/data/drawings"
    out.mkdir(parents=True, exist_ok=True)
    pictures = {"pavilion": draw(), **kanji_pictures()}
    for name, img in pictures.items():
        cv2.imwrite(str(out / f"{name}.png"), img)
        print(out / f"{name}.png")
