"""A raster line drawing as the planners' :class:`Drawing` (file → grayscale → ink mask).

The reading and thresholding are the foundation's (:mod:`robodraw_core.imageio`); this
module only wraps their result in the plan's input type.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from planners.types import Drawing
from robodraw_core.errors import InputError
from robodraw_core.imageio import Polarity, PolarityWarning, binarize, read_gray

__all__ = ["PolarityWarning", "load_drawing"]


def load_drawing(path: str | Path, px_per_mm: float = 1 / 0.3, *,
                 threshold: str | int = "otsu", polarity: Polarity = "auto") -> Drawing:
    """Load a raster line drawing as a :class:`Drawing` (ink = True), 0.3 mm/px by default.

    Colour images are converted to luminance, alpha is composited over white paper, and a
    white-on-black image is detected and inverted (a :class:`PolarityWarning` says so).
    """
    if not (isinstance(px_per_mm, (int, float)) and px_per_mm > 0 and np.isfinite(px_per_mm)):
        raise InputError(f"{path}: px_per_mm must be a positive number, got {px_per_mm!r}")
    img = read_gray(path)
    ink, inverted = binarize(img.gray, threshold, polarity, source=str(path))
    if inverted and polarity == "auto":
        warnings.warn(f"{path}: looks like light ink on a dark ground; inverted it "
                      "(pass polarity='dark_on_light' to keep it)", PolarityWarning, stacklevel=2)
    return Drawing(ink=ink, px_per_mm=float(px_per_mm), source=str(path), gray=img.gray)
