"""2-D brush templates (thesis §6.2, Fig 6.4/6.13/6.15/6.19): a library of sizes chosen by pressure.

A template is a convex footprint in its own frame: x along the *front direction* (the
trajectory tangent), y to the side, origin at its centroid (Fig 6.5a). The thesis stores 50
sizes; size grows linearly with pressure ("greater the writing pressure, larger the
footprint"). Three kinds:

- ``circular_spray``: discs from 2×2 to 100×100 px with a sprayed rim (Fig 6.13);
- ``water_drop``: drops with a round head in front and a pointed tail, 2×1 to 100×50 px (Fig 6.15);
- ``water_drop_spray``: the drop with a sprayed rim (Fig 6.19, used for the Lan Ting character).

The *ink* of a stamp is its solid core (a convex polygon, so a population renders fast with
``cv2.fillConvexPoly``); the spray rim is a sparse speckle that only the grey preview shows
(it is below the 50 % ink threshold the objectives and the IoU use).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np

from robodraw_core.errors import ConfigError

TemplateKind = Literal["circular_spray", "water_drop", "water_drop_spray"]
TEMPLATE_KINDS: tuple[str, ...] = ("circular_spray", "water_drop", "water_drop_spray")
_SHIFT = 4  # fixed-point bits for cv2 polygon filling (1/16 px)


def _unit_outline(kind: str, n_vertices: int) -> np.ndarray:
    """Outline of a size-1 template (length 1 along x), centroid at the origin, (V, 2)."""
    if kind == "circular_spray":
        th = np.linspace(0.0, 2 * np.pi, n_vertices, endpoint=False)
        return 0.5 * np.stack([np.cos(th), np.sin(th)], axis=1)
    # water drop: head circle of radius w/2 (w = 0.5) touching x = +0.5, tail point at x = -0.5;
    # the outline is the convex hull of the circle and the tail (tangent lines from the tail).
    r = 0.25
    c = 0.5 - r
    d = c + 0.5  # tail-to-head-centre distance
    alpha = np.arccos(r / d)  # half-angle of the visible arc seen from the tail, about the centre
    th = np.linspace(-(np.pi - alpha), np.pi - alpha, n_vertices - 1)
    arc = np.stack([c + r * np.cos(th), r * np.sin(th)], axis=1)
    poly = np.vstack([arc, [[-0.5, 0.0]]])
    # shift the polygon's area centroid to the origin (the stamping point, Fig 6.5a)
    x, y = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cross = x * y1 - x1 * y
    area = cross.sum() / 2
    cx = ((x + x1) * cross).sum() / (6 * area)
    return poly - np.array([cx, 0.0])


@dataclass(frozen=True)
class BrushLibrary:
    """``n_sizes`` templates of one kind; pressure in [pres_min, pres_max] picks the size
    linearly."""

    kind: str = "water_drop"
    n_sizes: int = 50
    min_size_px: float = 2.0
    max_size_px: float = 100.0
    pres_min: float = 1.0
    pres_max: float = 50.0
    n_vertices: int = 20

    def __post_init__(self) -> None:
        if self.kind not in TEMPLATE_KINDS:
            raise ConfigError(f"template: expected one of {list(TEMPLATE_KINDS)}, "
                              f"got {self.kind!r}")
        if self.n_sizes < 2 or not (0 < self.min_size_px < self.max_size_px):
            raise ConfigError(f"template sizes: need n_sizes >= 2 and 0 < min < max, got "
                              f"{self.n_sizes}, {self.min_size_px}, {self.max_size_px}")
        if not self.pres_min < self.pres_max:
            raise ConfigError(f"pressure range: need pres_min < pres_max, got "
                              f"[{self.pres_min}, {self.pres_max}]")

    # --- size from pressure ------------------------------------------------------------------
    @property
    def aspect(self) -> float:
        """Width / length of the footprint (1 for discs, 1/2 for drops)."""
        return 1.0 if self.kind == "circular_spray" else 0.5

    @property
    def has_spray(self) -> bool:
        return self.kind in ("circular_spray", "water_drop_spray")

    def index(self, pressure: np.ndarray | float) -> np.ndarray:
        """Template index 0..n_sizes-1 for a pressure (linear, clipped, rounded)."""
        p = np.clip(np.asarray(pressure, dtype=np.float64), self.pres_min, self.pres_max)
        return np.rint((p - self.pres_min) / (self.pres_max - self.pres_min)
                       * (self.n_sizes - 1)).astype(np.int64)

    def sizes_px(self) -> np.ndarray:
        """Footprint length (px, along the tangent) of every template."""
        return np.linspace(self.min_size_px, self.max_size_px, self.n_sizes)

    def size_px(self, pressure: np.ndarray | float) -> np.ndarray:
        """Footprint length (px) of the template a pressure selects."""
        return self.sizes_px()[self.index(pressure)]

    def width_px(self, pressure: np.ndarray | float) -> np.ndarray:
        """Footprint width (px, across the tangent): what the stroke width follows."""
        return self.size_px(pressure) * self.aspect

    def pressure_for_width(self, width_px: np.ndarray | float) -> np.ndarray:
        """The (continuous) pressure whose template is ``width_px`` wide: the inverse map."""
        size = np.asarray(width_px, dtype=np.float64) / self.aspect
        frac = (size - self.min_size_px) / (self.max_size_px - self.min_size_px)
        return np.clip(self.pres_min + frac * (self.pres_max - self.pres_min), self.pres_min,
                       self.pres_max)

    # --- geometry ----------------------------------------------------------------------------
    def unit_outline(self) -> np.ndarray:
        return _unit_outline(self.kind, self.n_vertices)

    def polygons(self, centres: np.ndarray, angles: np.ndarray, pressure: np.ndarray,
                 scale: float = 1.0) -> np.ndarray:
        """Stamp outlines (..., V, 2) in px for centres (..., 2), tangent angles (rad), pressures.

        ``scale`` converts template px to the raster's px (the GA renders at reduced size).
        """
        size = self.size_px(pressure) * scale
        u = self.unit_outline()  # (V, 2)
        ca, sa = np.cos(angles)[..., None], np.sin(angles)[..., None]
        lx = u[:, 0] * size[..., None]
        ly = u[:, 1] * size[..., None]
        x = centres[..., 0:1] + ca * lx - sa * ly
        y = centres[..., 1:2] + sa * lx + ca * ly
        return np.stack([x, y], axis=-1)

    def raster(self, pressure: float, angle_deg: float = 0.0, seed: int = 0) -> np.ndarray:
        """The template image (uint8 ink density, 255 = full ink) for display and inspection."""
        size = float(self.size_px(pressure))
        spray = 1.3 if self.has_spray else 1.0
        half = int(np.ceil(size * spray * 0.75)) + 2  # the drop centroid sits off-centre
        img = np.zeros((2 * half + 1, 2 * half + 1), np.uint8)
        centre = np.array([half, half], float)
        ang = np.deg2rad(angle_deg)
        if self.has_spray:
            rim = self.polygons(centre, np.array(ang), np.array(pressure), scale=spray)
            ring = np.zeros_like(img)
            cv2.fillConvexPoly(ring, np.round(rim * (1 << _SHIFT)).astype(np.int32), 1,
                               cv2.LINE_8, _SHIFT)
            rng = np.random.default_rng(seed)
            speck = (rng.random(img.shape) < 0.35) & (ring > 0)
            img[speck] = 110
        core = self.polygons(centre, np.array(ang), np.array(pressure))
        cv2.fillConvexPoly(img, np.round(core * (1 << _SHIFT)).astype(np.int32), 255,
                           cv2.LINE_8, _SHIFT)
        return img


def fill_stamps(canvas: np.ndarray, polys: np.ndarray, value: int = 1) -> np.ndarray:
    """Fill every convex stamp outline of ``polys`` (K, V, 2) into ``canvas`` (union), in place."""
    fixed = np.round(polys * (1 << _SHIFT)).astype(np.int32)
    for p in fixed:
        cv2.fillConvexPoly(canvas, p, value, cv2.LINE_8, _SHIFT)
    return canvas


def render_gray(shape: tuple[int, int], library: BrushLibrary, centres: np.ndarray,
                angles: np.ndarray, pressure: np.ndarray, seed: int = 0) -> np.ndarray:
    """Grey preview (uint8, ink black on white) of a stroke: solid cores plus the spray rim."""
    ink = np.zeros(shape, np.uint8)
    if library.has_spray:
        rim = np.zeros(shape, np.uint8)
        fill_stamps(rim, library.polygons(centres, angles, pressure, scale=1.3))
        speck = np.random.default_rng(seed).random(shape) < 0.35
        ink[(rim > 0) & speck] = 110
    fill_stamps(ink, library.polygons(centres, angles, pressure), 255)
    return (255 - ink).astype(np.uint8)
