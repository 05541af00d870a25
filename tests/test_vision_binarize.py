"""Ink masks under a strong lighting gradient keep stroke widths and find no false ink."""

from __future__ import annotations

import cv2
import numpy as np

from robodraw_env.vision.binarize import ink_mask
from robodraw_env.vision.width import median_width_px


def test_gradient_and_blur_keep_widths():
    h, w = 200, 400
    truth = np.zeros((h, w), np.uint8)
    for k, t in enumerate((3, 6, 18)):
        cv2.line(truth, (30, 40 + 60 * k), (370, 40 + 60 * k), 1, t)
    light = np.linspace(1.0, 0.35, w)[None, :] * np.linspace(1.0, 0.8, h)[:, None]
    img = (230 * (1 - truth) + 25 * truth) * light
    img = cv2.GaussianBlur(img, (0, 0), 1.0) + np.random.default_rng(0).normal(0, 3, (h, w))
    m = ink_mask(np.clip(img, 0, 255).astype(np.uint8))
    # a global threshold would swallow the dark side; ours finds no ink off the strokes
    near = cv2.dilate(truth, np.ones((5, 5), np.uint8)).astype(bool)
    assert not (m & ~near).any()
    for k in range(3):
        band = np.zeros_like(truth, bool)
        band[40 + 60 * k - 20:40 + 60 * k + 20, 40:360] = True
        assert abs(median_width_px(m & band) - median_width_px(truth.astype(bool) & band)) <= 1.0
    global_thr = img < img.mean() * 0.7
    assert (global_thr & ~near).sum() > 1000  # what the naive rule does on this picture


def test_blank_paper_has_no_ink():
    img = np.full((100, 100), 200.0) * np.linspace(1, 0.5, 100)[None]
    img += np.random.default_rng(1).normal(0, 3, img.shape)
    assert not ink_mask(np.clip(img, 0, 255).astype(np.uint8)).any()


def test_bool_passes_through_and_rgb_is_accepted():
    m = np.zeros((50, 50), bool)
    m[20:30, 5:45] = True
    assert ink_mask(m) is m
    rgb = np.repeat(np.where(m, 20, 220).astype(np.uint8)[..., None], 3, axis=2)
    assert (ink_mask(rgb) == m).all()
