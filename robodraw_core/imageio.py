"""Read and validate raster images: file → 8-bit grayscale → binary ink mask.

``planners.drawing_io.load_drawing`` builds a :class:`~planners.types.Drawing` from these.

Every bad input gets an :class:`InputError` that names the file and the problem, so the
command line can print it as one line. Size limits: each side 8–10 000 px and at most
40 megapixels (a 580 × 580 drawing is 0.34 MP; the limit keeps memory of the skeleton and
distance transforms below ~1 GB).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from robodraw_core.errors import InputError

MIN_SIDE_PX = 8
MAX_SIDE_PX = 10_000
MAX_PIXELS = 40_000_000
Polarity = Literal["auto", "dark_on_light", "light_on_dark"]


class PolarityWarning(UserWarning):
    """The image looked like light ink on a dark ground and was inverted."""


@dataclass(frozen=True)
class LoadedImage:
    """A decoded image as 8-bit grayscale, with what was done to get there."""

    gray: np.ndarray  # uint8 (H, W), 0 = black
    had_alpha: bool
    was_colour: bool


def read_gray(path: str | Path) -> LoadedImage:
    """Decode any raster Pillow reads into 8-bit grayscale; alpha is composited on white."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if p.is_dir():
        raise InputError(f"{p}: is a directory, expected an image file")
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(p) as im:
                w, h = im.size
                _check_size(p, w, h)
                im.load()
                mode = im.mode
                had_alpha = mode in ("RGBA", "LA", "PA") or (mode == "P" and "transparency" in im.info)
                was_colour = mode not in ("1", "L", "LA", "I", "I;16", "I;16B", "I;16L", "F")
                if mode in ("I", "I;16", "I;16B", "I;16L", "F"):
                    a = np.asarray(im, dtype=np.float64)
                    lo, hi = float(a.min()), float(a.max())
                    gray = np.zeros(a.shape, np.uint8) if hi <= lo else \
                        np.round((a - lo) / (hi - lo) * 255).astype(np.uint8)
                else:
                    if had_alpha:
                        rgba = np.asarray(im.convert("RGBA"), dtype=np.float64)
                        alpha = rgba[..., 3:4] / 255.0
                        rgb = rgba[..., :3] * alpha + 255.0 * (1 - alpha)
                        gray = np.round(rgb @ np.array([0.299, 0.587, 0.114])).astype(np.uint8)
                    else:
                        gray = np.asarray(im.convert("L"), dtype=np.uint8)
    except InputError:
        raise
    except UnidentifiedImageError:
        raise InputError(f"{p}: not an image file (or a format Pillow cannot read)") from None
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise InputError(f"{p}: image too large (limit {MAX_SIDE_PX} px a side, "
                         f"{MAX_PIXELS // 1_000_000} MP)") from None
    except (OSError, SyntaxError, ValueError) as exc:
        raise InputError(f"{p}: unreadable or truncated image ({exc})") from None
    if gray.ndim != 2:
        raise InputError(f"{p}: expected a 2-D image, got shape {gray.shape}")
    return LoadedImage(gray=np.ascontiguousarray(gray), had_alpha=had_alpha, was_colour=was_colour)


def _check_size(p: Path, w: int, h: int) -> None:
    if min(w, h) < MIN_SIDE_PX:
        raise InputError(f"{p}: image is {w}×{h} px; each side must be at least {MIN_SIDE_PX} px")
    if max(w, h) > MAX_SIDE_PX or w * h > MAX_PIXELS:
        raise InputError(f"{p}: image is {w}×{h} px; the limit is {MAX_SIDE_PX} px a side and "
                         f"{MAX_PIXELS // 1_000_000} MP (downscale it first)")


def otsu_threshold(gray: np.ndarray) -> int:
    """Otsu's threshold on an 8-bit image: pixels ``<= t`` are the dark class."""
    hist = np.bincount(gray.ravel(), minlength=256).astype(np.float64)
    p = hist / hist.sum()
    omega = np.cumsum(p)
    mu = np.cumsum(p * np.arange(256))
    mu_t = mu[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma_b = (mu_t * omega - mu) ** 2 / (omega * (1 - omega))
    sigma_b[~np.isfinite(sigma_b)] = -1
    return int(np.argmax(sigma_b))


def binarize(gray: np.ndarray, threshold: str | int = "otsu", polarity: Polarity = "auto",
             source: str = "image") -> tuple[np.ndarray, bool]:
    """Ink mask (True = ink) and whether the polarity was inverted.

    ``threshold`` is ``"otsu"`` or a gray level (ink is ``<= level`` for dark ink). With
    ``polarity="auto"`` an image whose dark class covers more than half the sheet is taken
    as light ink on a dark ground (a line drawing is mostly paper) and inverted.
    """
    lo, hi = int(gray.min()), int(gray.max())
    if hi - lo < 16:
        what = "blank (no ink)" if lo >= 128 else "all ink (uniformly dark)"
        raise InputError(f"{source}: image is {what}: gray levels span only {lo}..{hi}")
    if threshold == "otsu":
        t = otsu_threshold(gray)
    elif isinstance(threshold, (int, np.integer)) and not isinstance(threshold, bool) \
            and 0 <= int(threshold) <= 254:
        t = int(threshold)
    else:
        raise InputError(f"{source}: threshold must be 'otsu' or a gray level 0..254, "
                         f"got {threshold!r}")
    dark = gray <= t
    frac = float(dark.mean())
    inverted = False
    if polarity == "light_on_dark" or (polarity == "auto" and frac > 0.5):
        ink = ~dark
        inverted = True
    elif polarity in ("auto", "dark_on_light"):
        ink = dark
    else:
        raise InputError(f"{source}: polarity must be auto, dark_on_light or light_on_dark, "
                         f"got {polarity!r}")
    n = int(ink.sum())
    if n == 0:
        raise InputError(f"{source}: no ink found after thresholding at gray level {t}")
    if n == ink.size:
        raise InputError(f"{source}: the whole image is ink after thresholding at gray level {t}")
    if float(ink.mean()) > 0.6:
        raise InputError(f"{source}: {ink.mean():.0%} of the image is ink: not a line drawing "
                         "(set polarity explicitly if this is intended)")
    return ink, inverted
