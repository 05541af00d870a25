"""The stroke as a GA problem: chromosome coding, curve and pressure bases, objective.

A chromosome is binary (§6.4 item 7, Eqn 5.4): one gene per control-point group C_i (which of
its candidate points the curve uses) and ``n`` pressure genes P_i in [pres_min, pres_max]. The
objective (minimised, §6.3) is ``w1·p1 + w2·p2`` unpainted inner / outer pixels (Eqn 5.1) +
``w3·p3' + w4·p4'`` painted skin / out-of-skin pixels (Eqn 5.2) + ``w5·Σ|ΔP|`` (Eqn 5.3),
evaluated for a whole population at once on the stroke resized to the GA's working size.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from planners.brush_templates import BrushLibrary, fill_stamps
from planners.stroke_config import StrokeGAConfig
from planners.stroke_groups import (
    ControlGroups,
    bernstein_basis,
    catmull_rom_basis,
    control_groups,
)
from planners.stroke_regions import StrokeRegions, stroke_regions


@dataclass
class GeneCoding:
    """Bit layout: group genes then pressure genes; values = bits @ weights (one matmul)."""

    sizes: np.ndarray  # (m,) candidate points per group
    bits: np.ndarray  # (m + n,) bits per gene
    weights: np.ndarray  # (l_bit, m + n) powers of two
    n_levels: int  # pressure levels pres_max - pres_min + 1

    @classmethod
    def build(cls, sizes: list[int], n_pressure: int, n_levels: int) -> GeneCoding:
        """The coding of ``len(sizes)`` groups and ``n_pressure`` genes of ``n_levels`` each."""
        gb = [int(np.ceil(np.log2(s))) if s > 1 else 0 for s in sizes]
        pb = int(np.ceil(np.log2(n_levels)))
        bits = np.array(gb + [pb] * n_pressure)
        w = np.zeros((int(bits.sum()), len(bits)))
        pos = 0
        for g, b in enumerate(bits):
            w[pos:pos + b, g] = 2.0 ** np.arange(b - 1, -1, -1)
            pos += b
        return cls(np.array(sizes), bits, w, n_levels)

    @property
    def l_bit(self) -> int:
        """Chromosome length in bits."""
        return int(self.bits.sum())

    def decode(self, pop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, l_bit) bits → group indices (N, m) and pressure levels 0.. (N, n)."""
        v = pop.astype(np.float64) @ self.weights
        span = 2.0 ** self.bits
        m = len(self.sizes)
        idx = np.floor(v[:, :m] * self.sizes / span[:m]).astype(np.int64)
        lev = np.floor(v[:, m:] * self.n_levels / span[m:]).astype(np.int64)
        return idx, lev

    def encode(self, idx: np.ndarray, lev: np.ndarray) -> np.ndarray:
        """Inverse of ``decode`` for one individual."""
        span = 2.0 ** self.bits
        m = len(self.sizes)
        vals = np.concatenate([np.ceil(idx * span[:m] / self.sizes),
                               np.ceil(lev * span[m:] / self.n_levels)])
        out = np.zeros(self.l_bit, np.uint8)
        pos = 0
        for v, b in zip(vals.astype(np.int64), self.bits):
            for k in range(b):
                out[pos + k] = (v >> (b - 1 - k)) & 1
            pos += b
        return out


@dataclass
class StrokeProblem:
    """A stroke prepared for the GA: groups, coding, bases and the reduced-size cost map."""

    groups: ControlGroups
    coding: GeneCoding
    library: BrushLibrary
    all_points: np.ndarray  # (sum n_i, 2) crop px
    offsets: np.ndarray  # (m,)
    curve_basis: np.ndarray  # (K, m) the curve points the objective stamps
    pres_basis: np.ndarray  # (K, n)
    scale: float
    small_shape: tuple[int, int]
    regions: StrokeRegions
    cost: np.ndarray
    const: float
    w5: float
    pres_min: int
    full_library: BrushLibrary  # the result is rendered with these: all n_curve_points
    full_basis: np.ndarray
    full_pbasis: np.ndarray

    def trajectory(self, idx: np.ndarray, lev: np.ndarray, basis: np.ndarray | None = None,
                   pbasis: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Curve points (N, K, 2) crop px, tangent angles (N, K) rad, pressures (N, K)."""
        basis = self.curve_basis if basis is None else basis
        pbasis = self.pres_basis if pbasis is None else pbasis
        ctrl = self.all_points[self.offsets[None] + idx]  # (N, m, 2)
        pts = np.einsum("km,nmd->nkd", basis, ctrl)
        d = np.gradient(pts, axis=1) if pts.shape[1] > 1 else np.zeros_like(pts)
        ang = np.arctan2(d[..., 1], d[..., 0])
        pres = (lev + self.pres_min).astype(np.float64) @ pbasis.T
        return pts, ang, pres

    def evaluate(self, pop: np.ndarray) -> np.ndarray:
        """Objective of every individual (in full-resolution pixel units)."""
        idx, lev = self.coding.decode(pop)
        return self.evaluate_genes(idx, lev)

    def evaluate_genes(self, idx: np.ndarray, lev: np.ndarray) -> np.ndarray:
        """Objective for decoded genes: group indices (N, m), pressure levels (N, n)."""
        pts, ang, pres = self.trajectory(idx, lev)
        polys = self.library.polygons(pts * self.scale, ang, pres, scale=self.scale)
        canvas = np.zeros((len(idx),) + self.small_shape, np.uint8)
        for i in range(len(idx)):
            fill_stamps(canvas[i], polys[i])
        flat = canvas.reshape(len(idx), -1).astype(np.float32)
        region = self.const + flat @ self.cost.ravel()
        smooth = self.w5 * np.abs(np.diff(lev, axis=1)).sum(axis=1)
        return region / self.scale**2 + smooth

    def render(self, idx: np.ndarray, lev: np.ndarray) -> np.ndarray:
        """The ink of one individual's genes (1, m) / (1, n) at the working size."""
        pts, ang, pres = self.trajectory(idx, lev)
        polys = self.library.polygons(pts[0] * self.scale, ang[0], pres[0], scale=self.scale)
        return fill_stamps(np.zeros(self.small_shape, np.uint8), polys).astype(bool)


def interp_basis(n_samples: int, n_knots: int) -> np.ndarray:
    """(n_samples, n_knots) linear interpolation between evenly spaced pressure points."""
    u = np.linspace(0.0, n_knots - 1, n_samples)
    j = np.minimum(u.astype(int), n_knots - 2)
    t = u - j
    b = np.zeros((n_samples, n_knots))
    b[np.arange(n_samples), j] = 1 - t
    b[np.arange(n_samples), j + 1] += t
    return b


def prepare_problem(crop: np.ndarray, cfg: StrokeGAConfig,
                    start_hint: np.ndarray | None) -> StrokeProblem:
    """The stroke ``crop`` as a GA problem at the GA's working size (``ga_max_side_px``)."""
    groups = control_groups(crop, m=cfg.n_groups or None, inv=cfg.cp_spacing_px,
                            lateral=cfg.lateral, end_reach=cfg.end_reach, curve=cfg.curve,
                            n_curve_points=cfg.n_curve_points, start_hint=start_hint,
                            max_groups=cfg.max_groups, spur_min=cfg.excursion_min)
    lib = cfg.library(2.0 * float(groups.halfwidth.max()))
    n_levels = cfg.pres_max - cfg.pres_min + 1
    coding = GeneCoding.build(groups.sizes, cfg.n_pressure, n_levels)
    all_points = np.vstack(groups.points)
    offsets = np.concatenate([[0], np.cumsum(groups.sizes)[:-1]]).astype(np.int64)
    basis_fn = bernstein_basis if cfg.curve == "bezier" else catmull_rom_basis
    full_basis = basis_fn(cfg.n_curve_points, groups.m)
    full_pbasis = interp_basis(cfg.n_curve_points, cfg.n_pressure)
    # the working-size fields (regions, cost map) are filled in by at_resolution
    prob = StrokeProblem(groups, coding, lib, all_points, offsets, full_basis, full_pbasis,
                         1.0, crop.shape, None, None, 0.0,  # type: ignore[arg-type]
                         cfg.weights[4], cfg.pres_min, lib, full_basis, full_pbasis)
    return at_resolution(prob, crop, cfg, cfg.ga_max_side_px, cfg.ga_vertices)


def at_resolution(prob: StrokeProblem, crop: np.ndarray, cfg: StrokeGAConfig, max_side: int,
                  n_vertices: int) -> StrokeProblem:
    """The problem evaluated on the stroke resized to ``max_side``, with about one stamp per
    ``stamp_spacing_px`` of curve there (fewer stamps at low resolution look the same)."""
    scale, small_shape, regions, cost, const = _raster(
        crop, cfg, max_side, 2.0 * float(np.median(prob.groups.halfwidth)))
    length = float(len(prob.groups.spine)) * scale
    k = int(np.clip(round(length / cfg.stamp_spacing_px), 24, cfg.n_curve_points))
    basis_fn = bernstein_basis if cfg.curve == "bezier" else catmull_rom_basis
    lib = dataclasses.replace(prob.full_library, n_vertices=n_vertices)
    return dataclasses.replace(prob, library=lib, curve_basis=basis_fn(k, prob.groups.m),
                               pres_basis=interp_basis(k, cfg.n_pressure), scale=scale,
                               small_shape=small_shape, regions=regions, cost=cost, const=const)


def _raster(crop: np.ndarray, cfg: StrokeGAConfig, max_side: int, width_px: float = 0.0
            ) -> tuple[float, tuple[int, int], StrokeRegions, np.ndarray, float]:
    """The sample stroke resized to at most ``max_side`` px — but not so far that its median
    width ``width_px`` drops below ``ga_min_width_px`` — its regions and cost map."""
    h, w = crop.shape
    scale = min(1.0, max_side / max(h, w))
    if width_px > 0:
        scale = min(1.0, max(scale, cfg.ga_min_width_px / width_px))
    small_shape = (max(1, int(round(h * scale))), max(1, int(round(w * scale))))
    small = cv2.resize(crop.astype(np.float32), (small_shape[1], small_shape[0]),
                       interpolation=cv2.INTER_AREA) >= 0.5
    if not small.any():
        small = cv2.resize(crop.astype(np.uint8), (small_shape[1], small_shape[0]),
                           interpolation=cv2.INTER_NEAREST).astype(bool) | small
    # the exact scale of the resized grid (x and y differ by rounding; use the mean)
    scale = 0.5 * (small_shape[0] / h + small_shape[1] / w)
    regions = stroke_regions(small, cfg.regions)
    cost, const = regions.cost_map(cfg.weights[:4])
    return scale, small_shape, regions, cost, const
