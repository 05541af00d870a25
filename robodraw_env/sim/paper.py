"""Uneven paper: a smooth random height field over the sheet, in mm (thesis Fig 5.7).

At z = 0 the brush just touches the *nominal* surface, so wherever the paper sags the tip is in
the air and the trace breaks; pressing deeper fills it in. The field lives on a coarse grid
(``grid_mm``) and is interpolated bilinearly, so sampling thousands of path points is cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class HeightField:
    """Paper height (mm, + = towards the brush) on a grid starting at ``origin_mm``."""

    heights: np.ndarray  # (ny, nx) float64
    origin_mm: tuple[float, float]
    grid_mm: float

    def sample(self, xy_mm: np.ndarray) -> np.ndarray:
        """Heights (mm) at ``xy_mm`` (N, 2), bilinear, clamped at the border."""
        xy = np.asarray(xy_mm, float).reshape(-1, 2)
        ny, nx = self.heights.shape
        gx = np.clip((xy[:, 0] - self.origin_mm[0]) / self.grid_mm, 0.0, nx - 1.000001)
        gy = np.clip((xy[:, 1] - self.origin_mm[1]) / self.grid_mm, 0.0, ny - 1.000001)
        ix, iy = gx.astype(np.intp), gy.astype(np.intp)
        fx, fy = gx - ix, gy - iy
        h = self.heights
        top = h[iy, ix] * (1 - fx) + h[iy, ix + 1] * fx
        bot = h[iy + 1, ix] * (1 - fx) + h[iy + 1, ix + 1] * fx
        return top * (1 - fy) + bot * fy

    def __add__(self, other: HeightField) -> HeightField:
        if other.heights.shape != self.heights.shape or other.origin_mm != self.origin_mm:
            raise ValueError("height fields on different grids")
        return HeightField(self.heights + other.heights, self.origin_mm, self.grid_mm)


def smooth_field(rng: np.random.Generator, size_mm: tuple[float, float],
                 origin_mm: tuple[float, float], grid_mm: float, correlation_mm: float,
                 std_mm: float, tilt_mm_per_100mm: float = 0.0) -> HeightField:
    """A zero-mean Gaussian random field of RMS ``std_mm`` and correlation length
    ``correlation_mm``, plus a random planar tilt of ``tilt_mm_per_100mm`` magnitude."""
    w, h = size_mm
    nx = max(2, int(np.ceil(w / grid_mm)) + 2)
    ny = max(2, int(np.ceil(h / grid_mm)) + 2)
    white = rng.standard_normal((ny, nx))
    sigma = max(correlation_mm / grid_mm, 1e-3)
    field = cv2.GaussianBlur(white, (0, 0), sigmaX=sigma, sigmaY=sigma,
                             borderType=cv2.BORDER_REFLECT)
    field -= field.mean()
    s = field.std()
    field = field * (std_mm / s) if s > 0 else np.zeros_like(field)
    if tilt_mm_per_100mm > 0:
        ang = rng.uniform(0, 2 * np.pi)
        gy, gx = np.mgrid[0:ny, 0:nx].astype(float) * grid_mm
        gx -= gx.mean()
        gy -= gy.mean()
        field += tilt_mm_per_100mm / 100.0 * (np.cos(ang) * gx + np.sin(ang) * gy)
    return HeightField(field, (float(origin_mm[0]), float(origin_mm[1])), float(grid_mm))


def flat_field(size_mm: tuple[float, float], origin_mm: tuple[float, float],
               grid_mm: float = 10.0) -> HeightField:
    """A perfectly flat sheet (for calibration tests and model fitting)."""
    nx = max(2, int(np.ceil(size_mm[0] / grid_mm)) + 2)
    ny = max(2, int(np.ceil(size_mm[1] / grid_mm)) + 2)
    return HeightField(np.zeros((ny, nx)), (float(origin_mm[0]), float(origin_mm[1])), grid_mm)
