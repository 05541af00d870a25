"""A character: strokes separated by extraction, ordered, generated and recombined (Fig 6.27)."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np

from planners.stroke_character import generate_character, split_strokes
from planners.stroke_config import StrokeGAConfig
from planners.stroke_ga import generate_stroke

FAST = StrokeGAConfig(n_ind=24, n_gen=15, refine_rounds=6, ga_max_side_px=96,
                      refine_max_side_px=200)


def cross() -> np.ndarray:
    """十: a horizontal and a vertical stroke crossing."""
    img = np.zeros((140, 140), np.uint8)
    cv2.line(img, (20, 60), (120, 60), 1, 13)
    cv2.line(img, (70, 15), (70, 125), 1, 13)
    return img.astype(bool)


def test_split_finds_both_strokes_whole_in_order() -> None:
    ink = cross()
    masks, starts = split_strokes(ink)
    assert len(masks) == 2
    union = np.logical_or.reduce(masks)
    assert (union == ink).all()  # every ink pixel belongs to some stroke
    # the crossing belongs to both: each stroke stays whole
    assert all(m[60, 70] for m in masks)
    # calligraphic directions: the horizontal from the left, the vertical from the top
    kinds = sorted(("h" if np.ptp(m.nonzero()[1]) > np.ptp(m.nonzero()[0]) else "v",
                    tuple(np.round(s))) for m, s in zip(masks, starts))
    assert kinds[0][0] == "h" and kinds[0][1][0] < 40
    assert kinds[1][0] == "v" and kinds[1][1][1] < 35


def test_character_is_recombined_into_one_plan() -> None:
    ink = cross()
    res = generate_character(ink, FAST, np.random.default_rng(1))
    assert len(res.strokes) == 2 and len(res.plan.strokes) == 2
    assert res.iou > 0.85
    assert (res.ink == np.logical_or.reduce([r.ink for r in res.strokes])).all()
    assert res.image.shape == ink.shape and res.image[~res.ink].min() > 100
    assert all(len(s.z_per_point()) == len(s.points) for s in res.plan.strokes)


def test_thin_stroke_is_generated_in_its_own_pixels() -> None:
    img = np.zeros((50, 90), np.uint8)
    cv2.line(img, (10, 25), (80, 30), 1, 4)
    m = img.astype(bool)
    r = generate_stroke(m, dataclasses.replace(FAST, min_work_width_px=8.0),
                        np.random.default_rng(0))
    assert r.ink.shape == m.shape and r.iou > 0.7
    assert 5 < r.points[:, 0].min() < 20 and 70 < r.points[:, 0].max() < 85
    assert np.abs(r.points[:, 1] - (25 + 5 * (r.points[:, 0] - 10) / 70)).max() < 2.0
    assert np.median(r.width_px) < 7
