"""Ink masks from camera or rectified images, robust to uneven lighting.

A room lights a sheet unevenly (a brightness gradient, vignetting), so one global threshold
either loses faint ink on the dark side or calls paper ink. We divide by a local estimate of
the paper's brightness (a grey closing that removes strokes thinner than the kernel) and
threshold the reflectance half-way between paper and ink, which keeps stroke widths unbiased
under blur.
"""

from __future__ import annotations

import cv2
import numpy as np

from robodraw_core.errors import InputError


def to_gray(image: np.ndarray) -> np.ndarray:
    """float32 grey in [0, 255] from uint8/float grey or RGB; bool masks become ink = 0."""
    a = np.asarray(image)
    if a.dtype == bool:
        return np.where(a, 0.0, 255.0).astype(np.float32)
    if a.ndim == 3 and a.shape[2] in (3, 4):
        a = cv2.cvtColor(np.ascontiguousarray(a[..., :3]).astype(np.float32), cv2.COLOR_RGB2GRAY)
    elif a.ndim != 2:
        raise InputError(f"image: expected a 2-D grey or (H, W, 3) RGB array, got shape {a.shape}")
    a = a.astype(np.float32)
    if a.size and float(a.max()) <= 1.0 and np.asarray(image).dtype != np.uint8:
        a = a * 255.0
    return a


def paper_level(gray: np.ndarray, stroke_px: float = 12.0) -> np.ndarray:
    """Local brightness of the paper: grey closing (ink thinner than ``stroke_px`` removed), smoothed.

    Computed at reduced resolution: the light varies slowly, and this keeps it at ~1 ms.
    """
    h, w = gray.shape
    f = max(1, int(stroke_px // 6))
    small = cv2.resize(gray, (max(1, w // f), max(1, h // f)), interpolation=cv2.INTER_AREA) if f > 1 else gray
    k = int(2 * np.ceil(stroke_px / f) + 1)
    # odd reflection at the borders continues a lighting ramp linearly; even reflection or
    # replication would bend it and bias the paper level by ~10 % near the image edges
    p = int(k + 3 * (k / 2.0) + 1)
    padded = np.pad(small, p, mode="reflect", reflect_type="odd")
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))
    closed = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, kernel)
    closed = cv2.GaussianBlur(closed, (0, 0), sigmaX=k / 2.0)[p:-p, p:-p]
    if f > 1:
        closed = cv2.resize(closed, (w, h), interpolation=cv2.INTER_LINEAR)
    return np.maximum(closed, 1.0)


def reflectance(image: np.ndarray, stroke_px: float = 12.0) -> np.ndarray:
    """Image divided by the local paper level: paper ≈ 1, ink ≈ ink/paper albedo ratio (float32)."""
    g = to_gray(image)
    return np.clip(g / paper_level(g, stroke_px), 0.0, 1.5).astype(np.float32)


def ink_mask(image: np.ndarray, stroke_px: float = 24.0, level: float | None = None,
             min_contrast: float = 0.25) -> np.ndarray:
    """Bool mask, True = ink, of a grey/RGB image (or pass a bool mask through unchanged).

    ``stroke_px`` must exceed the widest stroke (the closing has to remove it). ``level`` is the
    reflectance threshold; by default half-way between paper (1) and the ink's reflectance (a
    low percentile of the image), which keeps blurred stroke widths unbiased. An image with no
    ink darker than ``1 - min_contrast`` gives an empty mask instead of thresholded noise.
    """
    a = np.asarray(image)
    if a.dtype == bool:
        if a.ndim != 2:
            raise InputError(f"image: a bool mask must be 2-D, got shape {a.shape}")
        return a
    r = reflectance(a, stroke_px)
    if level is None:
        sub = r[::2, ::2].ravel()
        ink = float(np.partition(sub, sub.size // 200)[sub.size // 200]) if sub.size else 1.0
        if ink > 1.0 - min_contrast:
            return np.zeros(r.shape, bool)
        level = 0.5 * (1.0 + max(ink, 0.0))
    return r < level
