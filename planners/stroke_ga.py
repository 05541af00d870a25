"""GA-based full brush-stroke generation (thesis chapter 6), automatic and vectorised.

A chromosome is binary (§6.4 item 7, Eqn 5.4): one gene per control-point group C_i (which of
its candidate points the curve uses) and ``n`` pressure genes P_i in [pres_min, pres_max]. The
trajectory is a curve over the chosen control points (a global Bezier as in the thesis, or a
Catmull-Rom spline, i.e. piecewise cubic Bezier, through them); the pressure is linearly
interpolated between the pressure points along it (Fig 6.11) and picks the size of a 2-D
brush template stamped at every curve point, turned to the tangent (Fig 6.5).

Objective (minimised, §6.3): ``w1·p1 + w2·p2`` unpainted inner / outer pixels (Eqn 5.1) +
``w3·p3' + w4·p4'`` painted skin / out-of-skin pixels (Eqn 5.2) + ``w5·Σ|ΔP|`` (Eqn 5.3).
Operators as the thesis (Chipperfield's GA toolbox): linear ranking fitness, stochastic
universal sampling of ``N_ind·p_s`` parents, multi-point crossover with ``p_c``, bit mutation
``p_m = 0.7 / l_bit``, fitness-based reinsertion (the best parents survive, so the best objective
never worsens).

Departures from the thesis (docs/thesis-errata.md §9), each chosen on the *tune* split, 16
hanzi-writer Kai strokes of 永天中之 (``benchmarks/stroke_eval.py --split tune``; with the true
start given: thesis-faithful settings 0.85 median IoU, the GA without the refinement 0.91,
everything 0.954); figures are quoted on the report split (``planners.stroke_bench``):

- control-point groups come from the stroke's skeleton and width (``planners.stroke_groups``),
  including out-and-back visits of skeleton side branches (a turn's pressed shoulder,
  ``excursion_min``); candidate points every 2 px (thesis 3);
- part of the initial population is seeded from the skeleton and the distance transform;
- populations are rendered at a reduced size (``ga_max_side_px``) with about one stamp per
  pixel of curve there, one ``cv2.fillConvexPoly`` per stamp; the result uses all 200 points;
- the 50 templates span the widths the stroke needs (``fit_library``) instead of 2–100 px;
- a greedy local search in gene space follows the GA at up to ``refine_max_side_px`` (the
  heuristic step the thesis's §6.5 proposes); ``refine_rounds: 0`` is the plain GA;
- strokes narrower than ``min_work_width_px`` are generated on an upsampled copy;
- circular templates by default: on Kai strokes they beat the water drop (0.954 vs 0.929);
- the seeded pressure is fitted by least squares along the whole seed curve (``ls_pressure``);
- after the GA, per-point pressure along its trajectory from the stroke's width there, kept
  where it paints better than the pressure points' interpolation (``polish_pressure``);
- :func:`plan_stroke` returns the skeleton walk (``planners.stroke_skeleton``) instead where it
  paints the stroke better, and says so (``source``).

Depth: the footprint width (mm) the pressure selects is turned into z with a linear brush
model, ``z = -(width - tip_width_mm) / width_per_mm_depth``; set both from the brush's
width-vs-z calibration (``robodraw calibrate``, thesis Fig 4.14) before executing.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import cv2
import numpy as np
from skimage.morphology import skeletonize

from planners.brush_templates import BrushLibrary, fill_stamps, render_gray
from planners.stroke_config import StrokeGAConfig, load_stroke_config
from planners.stroke_groups import (
    ControlGroups,
    bernstein_basis,
    catmull_rom_basis,
    control_groups,
)
from planners.stroke_polish import polish_pressure
from planners.stroke_regions import StrokeRegions, stroke_regions
from planners.stroke_result import StrokeResult, iou
from planners.stroke_skeleton import skeleton_plan
from planners.types import DrawingPlan, Junction, Stroke
from robodraw_core.errors import InputError

__all__ = ["StrokeGAConfig", "StrokeResult", "generate_stroke", "iou", "load_stroke_config",
           "plan_stroke", "results_to_plan"]


# --- chromosome coding ----------------------------------------------------------------------
@dataclass
class _Coding:
    """Bit layout: group genes then pressure genes; values = bits @ weights (one matmul)."""

    sizes: np.ndarray  # (m,) candidate points per group
    bits: np.ndarray  # (m + n,) bits per gene
    weights: np.ndarray  # (l_bit, m + n) powers of two
    n_levels: int  # pressure levels pres_max - pres_min + 1

    @classmethod
    def build(cls, sizes: list[int], n_pressure: int, n_levels: int) -> _Coding:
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
        vals = np.concatenate([np.ceil(idx * span[:m] / self.sizes), np.ceil(lev * span[m:] / self.n_levels)])
        out = np.zeros(self.l_bit, np.uint8)
        pos = 0
        for v, b in zip(vals.astype(np.int64), self.bits):
            for k in range(b):
                out[pos + k] = (v >> (b - 1 - k)) & 1
            pos += b
        return out


# --- GA operators (Chipperfield et al.'s toolbox, as in the thesis) ----------------------------
def ranking(obj: np.ndarray, sp: float = 2.0) -> np.ndarray:
    """Linear ranking fitness: best (lowest objective) gets ``sp``, worst ``2 - sp``."""
    n = len(obj)
    order = np.argsort(-obj, kind="stable")  # worst first
    fit = np.empty(n)
    fit[order] = 2 - sp + 2 * (sp - 1) * np.arange(n) / max(n - 1, 1)
    return fit


def sus(fitness: np.ndarray, n_sel: int, rng: np.random.Generator) -> np.ndarray:
    """Stochastic universal sampling: ``n_sel`` equally spaced pointers on the fitness wheel."""
    c = np.cumsum(fitness)
    ptr = rng.random() * c[-1] / n_sel + np.arange(n_sel) * c[-1] / n_sel
    sel = np.searchsorted(c, ptr, side="right")
    sel = np.minimum(sel, len(fitness) - 1)
    return rng.permutation(sel)


def crossover_mp(pop: np.ndarray, p_c: float, n_points: int, rng: np.random.Generator) -> np.ndarray:
    """Multi-point crossover of consecutive pairs, each pair with probability ``p_c``."""
    out = pop.copy()
    n, length = pop.shape
    n_pairs = n // 2
    if n_pairs == 0 or length < 2:
        return out
    do = rng.random(n_pairs) < p_c
    cuts = np.zeros((n_pairs, length), np.int64)
    k = min(n_points, length - 1)
    for i in np.nonzero(do)[0]:
        cuts[i, rng.choice(np.arange(1, length), size=k, replace=False)] = 1
    swap = (np.cumsum(cuts, axis=1) % 2).astype(bool)
    a, b = out[0:2 * n_pairs:2], out[1:2 * n_pairs:2]
    a_new = np.where(swap, b, a)
    b_new = np.where(swap, a, b)
    out[0:2 * n_pairs:2], out[1:2 * n_pairs:2] = a_new, b_new
    return out


def mutate(pop: np.ndarray, p_m: float, rng: np.random.Generator) -> np.ndarray:
    flip = rng.random(pop.shape) < p_m
    return np.where(flip, 1 - pop, pop).astype(np.uint8)


# --- the problem ---------------------------------------------------------------------------
@dataclass
class _Problem:
    """A stroke prepared for the GA: groups, coding, bases and the reduced-size cost map."""

    groups: ControlGroups
    coding: _Coding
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


def _interp_basis(n_samples: int, n_knots: int) -> np.ndarray:
    """(n_samples, n_knots) linear interpolation between evenly spaced pressure points."""
    u = np.linspace(0.0, n_knots - 1, n_samples)
    j = np.minimum(u.astype(int), n_knots - 2)
    t = u - j
    b = np.zeros((n_samples, n_knots))
    b[np.arange(n_samples), j] = 1 - t
    b[np.arange(n_samples), j + 1] += t
    return b


def _prepare(crop: np.ndarray, cfg: StrokeGAConfig, start_hint: np.ndarray | None) -> _Problem:
    groups = control_groups(crop, m=cfg.n_groups or None, inv=cfg.cp_spacing_px, lateral=cfg.lateral,
                            end_reach=cfg.end_reach, curve=cfg.curve, n_curve_points=cfg.n_curve_points,
                            start_hint=start_hint, max_groups=cfg.max_groups, spur_min=cfg.excursion_min)
    lib = cfg.library(2.0 * float(groups.halfwidth.max()))
    n_levels = cfg.pres_max - cfg.pres_min + 1
    coding = _Coding.build(groups.sizes, cfg.n_pressure, n_levels)
    all_points = np.vstack(groups.points)
    offsets = np.concatenate([[0], np.cumsum(groups.sizes)[:-1]]).astype(np.int64)
    basis_fn = bernstein_basis if cfg.curve == "bezier" else catmull_rom_basis
    full_basis = basis_fn(cfg.n_curve_points, groups.m)
    full_pbasis = _interp_basis(cfg.n_curve_points, cfg.n_pressure)
    prob = _Problem(groups, coding, lib, all_points, offsets, full_basis, full_pbasis,
                    1.0, crop.shape, None, None, 0.0, cfg.weights[4], cfg.pres_min,  # type: ignore[arg-type]
                    lib, full_basis, full_pbasis)
    return _at_resolution(prob, crop, cfg, cfg.ga_max_side_px, cfg.ga_vertices)


def _at_resolution(prob: _Problem, crop: np.ndarray, cfg: StrokeGAConfig, max_side: int,
                   n_vertices: int) -> _Problem:
    """The problem evaluated on the stroke resized to ``max_side``, with about one stamp per
    ``stamp_spacing_px`` of curve there (fewer stamps at low resolution look the same)."""
    scale, small_shape, regions, cost, const = _raster(crop, cfg, max_side,
                                                       2.0 * float(np.median(prob.groups.halfwidth)))
    length = float(len(prob.groups.spine)) * scale
    k = int(np.clip(round(length / cfg.stamp_spacing_px), 24, cfg.n_curve_points))
    basis_fn = bernstein_basis if cfg.curve == "bezier" else catmull_rom_basis
    lib = dataclasses.replace(prob.full_library, n_vertices=n_vertices)
    return dataclasses.replace(prob, library=lib, curve_basis=basis_fn(k, prob.groups.m),
                               pres_basis=_interp_basis(k, cfg.n_pressure), scale=scale,
                               small_shape=small_shape, regions=regions, cost=cost, const=const)


def _raster(crop: np.ndarray, cfg: StrokeGAConfig, max_side: int, width_px: float = 0.0) -> tuple[
        float, tuple[int, int], StrokeRegions, np.ndarray, float]:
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


def _refine(prob: _Problem, idx: np.ndarray, lev: np.ndarray,
            rounds: int) -> tuple[np.ndarray, np.ndarray, float, list[float]]:
    """Greedy local search in gene space (the heuristic step §6.5 asks for): every round
    evaluates all ±1 control-point and ±1/±2 pressure-level moves as one batch and takes the
    best single move, or all improving moves at once when that is better still."""
    idx, lev = idx.copy(), lev.copy()
    cur = float(prob.evaluate_genes(idx[None], lev[None])[0])
    m, n = len(idx), len(lev)
    sizes = prob.coding.sizes
    n_lev = prob.coding.n_levels
    trace = [cur]
    for _ in range(rounds):
        moves: list[tuple[int, int]] = []  # (gene, delta); genes >= m are pressure genes
        for g in range(m):
            for d in (-1, 1):
                if 0 <= idx[g] + d < sizes[g]:
                    moves.append((g, d))
        for j in range(n):
            for d in (-2, -1, 1, 2):
                if 0 <= lev[j] + d < n_lev:
                    moves.append((m + j, d))
        if not moves:
            break
        ci = np.repeat(idx[None], len(moves), 0)
        cl = np.repeat(lev[None], len(moves), 0)
        for k, (g, d) in enumerate(moves):
            if g < m:
                ci[k, g] += d
            else:
                cl[k, g - m] += d
        obj = prob.evaluate_genes(ci, cl)
        k_best = int(np.argmin(obj))
        if obj[k_best] >= cur - 1e-6:
            break
        # all improving moves together (the best one per gene)
        comb_i, comb_l = idx.copy(), lev.copy()
        best_per_gene: dict[int, tuple[float, int]] = {}
        for k, (g, d) in enumerate(moves):
            if obj[k] < cur and (g not in best_per_gene or obj[k] < best_per_gene[g][0]):
                best_per_gene[g] = (float(obj[k]), d)
        for g, (_, d) in best_per_gene.items():
            if g < m:
                comb_i[g] += d
            else:
                comb_l[g - m] += d
        comb = float(prob.evaluate_genes(comb_i[None], comb_l[None])[0]) if len(best_per_gene) > 1 else np.inf
        if comb < obj[k_best]:
            idx, lev, cur = comb_i, comb_l, comb
        else:
            idx, lev, cur = ci[k_best], cl[k_best], float(obj[k_best])
        trace.append(cur)
    return idx, lev, cur, trace


def _seed_levels(prob: _Problem, cfg: StrokeGAConfig, idx: np.ndarray) -> np.ndarray:
    """Pressure levels whose template width matches the stroke width along the seed curve.

    With ``ls_pressure`` (the refinement before the GA) the pressure points are the least-
    squares fit, through the linear interpolation between them, of the pressure each of the
    curve's points needs (its template as wide as the stroke there); otherwise the needed
    pressure is sampled at the pressure points alone.
    """
    zero = np.zeros((1, cfg.n_pressure), np.int64)
    pts, _, _ = prob.trajectory(idx[None], zero, prob.full_basis, prob.full_pbasis)
    pts = pts[0]
    if not cfg.ls_pressure:
        knots = np.linspace(0, cfg.n_curve_points - 1, cfg.n_pressure).round().astype(int)
        pts = pts[knots]
    d = np.linalg.norm(pts[:, None] - prob.groups.spine[None], axis=2)
    hw = prob.groups.halfwidth[d.argmin(axis=1)]
    need = prob.library.pressure_for_width(2.0 * hw + 1.0)
    if cfg.ls_pressure:
        need = np.linalg.lstsq(prob.full_pbasis, need, rcond=None)[0]
    return np.clip(np.rint(need) - cfg.pres_min, 0, prob.coding.n_levels - 1).astype(np.int64)


def _initial_population(prob: _Problem, cfg: StrokeGAConfig, rng: np.random.Generator) -> np.ndarray:
    """Random individuals (the thesis) plus a seeded share around the skeleton/width seed."""
    pop = rng.integers(0, 2, size=(cfg.n_ind, prob.coding.l_bit), dtype=np.uint8)
    n_seed = int(round(cfg.seed_fraction * cfg.n_ind))
    if n_seed == 0:
        return pop
    sizes = prob.coding.sizes
    idx0 = np.array(prob.groups.seed, np.int64)
    lev0 = _seed_levels(prob, cfg, idx0)
    for k in range(n_seed):
        if k == 0:
            idx, lev = idx0, lev0
        else:
            idx = np.clip(idx0 + rng.integers(-1, 2, size=idx0.shape), 0, sizes - 1)
            lev = np.clip(lev0 + rng.integers(-2, 3, size=lev0.shape), 0, prob.coding.n_levels - 1)
        pop[k] = prob.coding.encode(idx, lev)
    return pop


def _crop_box(mask: np.ndarray, margin: int) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(mask)
    return ys.min() - margin, ys.max() + 1 + margin, xs.min() - margin, xs.max() + 1 + margin


def generate_stroke(mask: np.ndarray, config: StrokeGAConfig | None = None,
                    rng: np.random.Generator | None = None,
                    start_hint: np.ndarray | None = None) -> StrokeResult:
    """Find a brush trajectory and pressure profile that paints the sample stroke ``mask``.

    ``mask``: 2-D array, True/nonzero = ink (one stroke). ``start_hint``: (x, y) near the end
    the brush should start from (default: top, or left for a horizontal stroke).
    Returns the trajectory in the mask's pixel frame with pressure, footprint width, depth
    (``z_mm``, ≤ 0), the rendering at full resolution, its IoU with the mask, the time taken
    and the best objective after every generation.
    """
    cfg = config or StrokeGAConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    m = np.asarray(mask)
    if m.ndim != 2:
        raise InputError(f"stroke mask: expected a 2-D image, got shape {m.shape}")
    m = m.astype(bool)
    if m.sum() < 3:
        raise InputError(f"stroke mask: needs at least 3 ink pixels, got {int(m.sum())}")
    dist = cv2.distanceTransform(np.pad(m.astype(np.uint8), 1), cv2.DIST_L2, 5)[1:-1, 1:-1]
    width = 2.0 * float(np.median(dist[skeletonize(m)])) if m.any() else 0.0
    k = int(min(8, np.ceil(cfg.min_work_width_px / max(width, 1e-6)))) if cfg.min_work_width_px > 0 else 1
    if k <= 1:
        return _generate(m, cfg, rng, start_hint, t0, float(dist.max()))
    # a thin stroke: work on a k-times larger copy, then scale the trajectory back
    big = np.repeat(np.repeat(m, k, axis=0), k, axis=1)
    hint = None if start_hint is None else np.asarray(start_hint, float) * k + (k - 1) / 2
    r = _generate(big, dataclasses.replace(cfg, px_per_mm=cfg.px_per_mm * k), rng, hint, t0,
                  float(dist.max()) * k)
    return _downscale(r, k, m, cfg, t0)


def plan_stroke(mask: np.ndarray, config: StrokeGAConfig | None = None,
                rng: np.random.Generator | None = None,
                start_hint: np.ndarray | None = None) -> StrokeResult:
    """The better of the GA's plan and the skeleton walk (``planners.stroke_skeleton``).

    Both paint the same stroke with the same templates; the one with the higher IoU against
    ``mask`` is returned, ``source`` says which (``"ga"`` / ``"skeleton"``) and ``other_iou``
    what the other reached. ``config.fallback = False`` returns the GA's plan alone.
    """
    cfg = config or StrokeGAConfig()
    t0 = time.perf_counter()
    ga = generate_stroke(mask, cfg, rng, start_hint)
    if not cfg.fallback:
        return ga
    sk = skeleton_plan(mask, cfg, start_hint)
    if ga.iou >= sk.iou:
        return dataclasses.replace(ga, other_iou=sk.iou, seconds=time.perf_counter() - t0)
    # keep the GA's search record beside the plan that beat it
    return dataclasses.replace(sk, other_iou=ga.iou, seconds=time.perf_counter() - t0,
                               history=ga.history, refine_history=ga.refine_history)


def _downscale(r: StrokeResult, k: int, mask: np.ndarray, cfg: StrokeGAConfig, t0: float) -> StrokeResult:
    """The result of a k-times upsampled stroke in the original pixels (re-rendered there)."""
    lib = r.library
    small = dataclasses.replace(lib, min_size_px=lib.min_size_px / k, max_size_px=lib.max_size_px / k)
    pts = (r.points - (k - 1) / 2) / k
    ang = np.deg2rad(r.angle_deg)
    ink = fill_stamps(np.zeros(mask.shape, np.uint8), small.polygons(pts, ang, r.pressure)).astype(bool)
    return dataclasses.replace(
        r, points=pts, width_px=r.width_px / k, control_points=(r.control_points - (k - 1) / 2) / k,
        ink=ink, image=render_gray(mask.shape, small, pts, ang, r.pressure), iou=iou(ink, mask),
        objective=r.objective / k**2, history=r.history / k**2, refine_history=r.refine_history / k**2,
        terms={n: (v / k**2 if n.startswith("p") and n != "pressure_variation" else v) for n, v in r.terms.items()},
        library=small, seconds=time.perf_counter() - t0)


def _generate(m: np.ndarray, cfg: StrokeGAConfig, rng: np.random.Generator, start_hint: np.ndarray | None,
              t0: float, max_dist: float) -> StrokeResult:
    # pad so the crop (stroke + room for the largest stamp) never leaves the array
    lib_need = cfg.library(2.0 * max_dist)
    if not cfg.fit_library:
        lib_need = max(cfg.library(), lib_need, key=lambda b: b.max_size_px)
    margin = int(np.ceil(0.65 * lib_need.max_size_px)) + 4
    ys, xs = np.nonzero(m)
    y0, y1, x0, x1 = ys.min() - margin, ys.max() + 1 + margin, xs.min() - margin, xs.max() + 1 + margin
    padded = np.pad(m, margin)
    crop = padded[y0 + margin:y1 + margin, x0 + margin:x1 + margin]
    hint = None if start_hint is None else np.asarray(start_hint, float) - [x0, y0]
    prob = _prepare(crop, cfg, hint)

    pop = _initial_population(prob, cfg, rng)
    obj = prob.evaluate(pop)
    history = [float(obj.min())]
    n_sel = max(2, int(round(cfg.n_ind * cfg.p_s)))
    p_m = cfg.mutation / prob.coding.l_bit
    for _ in range(cfg.n_gen):
        fit = ranking(obj, cfg.selective_pressure)
        parents = pop[sus(fit, n_sel, rng)]
        children = mutate(crossover_mp(parents, cfg.p_c, cfg.n_crossover_points, rng), p_m, rng)
        child_obj = prob.evaluate(children)
        # fitness-based reinsertion: the children replace the worst parents
        worst = np.argsort(obj)[::-1][: len(children)]
        pop[worst], obj[worst] = children, child_obj
        history.append(float(obj.min()))
    best = pop[int(np.argmin(obj))]
    idx, lev = prob.coding.decode(best[None])
    idx, lev = idx[0], lev[0]
    refine_trace: list[float] = []
    if cfg.refine_rounds > 0:
        fine = _at_resolution(prob, crop, cfg, cfg.refine_max_side_px, prob.full_library.n_vertices)
        idx, lev, _, refine_trace = _refine(fine, idx, lev, cfg.refine_rounds)
    best_obj = float(prob.evaluate_genes(idx[None], lev[None])[0])
    return _finish(prob, cfg, idx, lev, best_obj, np.array(history), m.shape, (x0, y0), t0, m, np.array(refine_trace))


def _finish(prob: _Problem, cfg: StrokeGAConfig, idx: np.ndarray, lev: np.ndarray, best_obj: float,
            history: np.ndarray, shape: tuple[int, int], origin: tuple[int, int], t0: float,
            mask: np.ndarray, refine_history: np.ndarray) -> StrokeResult:
    idx, lev = idx[None], lev[None]
    pts, ang, pres = prob.trajectory(idx, lev, prob.full_basis, prob.full_pbasis)
    pts, ang, pres = pts[0] + np.array(origin, float), ang[0], pres[0]
    lib = prob.full_library
    ink = fill_stamps(np.zeros(shape, np.uint8), lib.polygons(pts, ang, pres)).astype(bool)
    if cfg.polish_pressure:
        pres, ink = polish_pressure(mask, lib, pts, ang, pres, ink)
    image = render_gray(shape, lib, pts, ang, pres)
    width = lib.width_px(pres)
    width_mm = width / cfg.px_per_mm
    z = -np.clip((width_mm - cfg.tip_width_mm) / cfg.width_per_mm_depth, 0.0, cfg.max_depth_mm)
    ctrl = prob.all_points[prob.offsets + idx[0]] + np.array(origin, float)
    region_terms = prob.regions.terms(_render_small(prob, idx, lev))
    terms = {"p1_inner_unpainted": region_terms[0] / prob.scale**2,
             "p2_outer_unpainted": region_terms[1] / prob.scale**2,
             "p3_skin_painted": region_terms[2] / prob.scale**2,
             "p4_outskin_painted": region_terms[3] / prob.scale**2,
             "pressure_variation": float(np.abs(np.diff(lev[0])).sum())}
    return StrokeResult(points=pts, pressure=pres, width_px=width, angle_deg=np.rad2deg(ang), z_mm=z,
                        control_points=ctrl, pressure_genes=(lev[0] + cfg.pres_min).astype(float),
                        ink=ink, image=image, iou=iou(ink, mask), seconds=time.perf_counter() - t0,
                        history=history, objective=best_obj,
                        terms={k: round(float(v), 2) for k, v in terms.items()},
                        l_bit=prob.coding.l_bit, n_groups=prob.groups.m, template=lib.kind,
                        refine_rounds=max(0, len(refine_history) - 1), library=lib,
                        refine_history=refine_history)


def _render_small(prob: _Problem, idx: np.ndarray, lev: np.ndarray) -> np.ndarray:
    pts, ang, pres = prob.trajectory(idx, lev)
    polys = prob.library.polygons(pts[0] * prob.scale, ang[0], pres[0], scale=prob.scale)
    return fill_stamps(np.zeros(prob.small_shape, np.uint8), polys).astype(bool)


# --- from results to an executable plan --------------------------------------------------------
def results_to_plan(results: list[StrokeResult], image_shape: tuple[int, int],
                    px_per_mm: float = 1.0 / 0.3, source: str = "") -> DrawingPlan:
    """A ``DrawingPlan`` of the generated strokes, in the given order, with per-point depth and
    brush rotation (the template's front follows the tangent); a free-end node at each end."""
    strokes: list[Stroke] = []
    nodes: list[Junction] = []
    for i, r in enumerate(results):
        a, b = 2 * i, 2 * i + 1
        strokes.append(Stroke(id=i, points=r.points, z_mm=r.z_mm, rotation_deg=r.angle_deg,
                              start_node=a, end_node=b, width_px=float(np.median(r.width_px))))
        nodes.append(Junction(a, r.points[0], float(r.width_px[0]) / 2, "free_end", [(i, "start")]))
        nodes.append(Junction(b, r.points[-1], float(r.width_px[-1]) / 2, "free_end", [(i, "end")]))
    meta = {"generator": "stroke_ga", "strokes": [r.summary() for r in results]}
    return DrawingPlan(image_shape=(int(image_shape[0]), int(image_shape[1])), px_per_mm=px_per_mm,
                       strokes=strokes, junctions=nodes, source=source, meta=meta)
