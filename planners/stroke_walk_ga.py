"""The chapter-6 GA started from the skeleton walk, so that it can only make a stroke better.

The skeleton walk (``planners.stroke_skeleton``) already paints a brush stroke about as well as
discs along its skeleton; the GA run from scratch rarely beats it. Here the GA refines the
walk instead. A chromosome is binary, as the thesis's (Eqn 5.4): ``walk_ga_knots`` knots
evenly along the walk, each with a lateral-offset gene (the trajectory moves across the walk
by up to ±``walk_ga_lateral_px``) and a pressure-offset gene (±``walk_ga_pressure_levels``
levels), interpolated linearly along the walk between knots, plus one gene per end that runs
the trajectory on along its end tangent (the walk stops a tip radius short of the stroke's
ends). The gene value in the middle of each range means "no change", so the individual whose
genes are all in the middle *is the walk*.

The initial population is that seed individual and its mutants; selection, crossover and
mutation are the thesis's operators (``planners.stroke_ga_ops``) and fitness-based
reinsertion keeps the best individual, so the GA's best objective (1 − IoU at the working
resolution) never rises above the walk's. The result is rendered at full resolution and
compared with the walk there: whichever has the higher IoU is returned, so the refined stroke
is never below the walk it started from (``source`` ``"walk_ga"`` when the GA improved it,
``"skeleton"`` when it did not).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from planners.brush_templates import BrushLibrary, fill_stamps, render_gray
from planners.stroke_config import StrokeGAConfig
from planners.stroke_ga_ops import crossover_mp, mutate, ranking, sus
from planners.stroke_result import StrokeResult, iou
from planners.stroke_skeleton import skeleton_plan

_BITS = 3
"""Bits per gene: 8 values, the 5th (index 4) is "no change"."""
_MID = 1 << (_BITS - 1)


@dataclasses.dataclass
class _Walk:
    """The walk being refined, in the crop's pixels."""

    pts: np.ndarray  # (K, 2) xy
    ang: np.ndarray  # (K,) tangent angle (rad)
    pres: np.ndarray  # (K,) pressure
    normal: np.ndarray  # (K, 2) unit normal
    t: np.ndarray  # (K,) position along the walk, 0..1
    mask: np.ndarray  # the crop's ink
    lib: BrushLibrary
    stride: int  # render every stride-th point while searching


def _decode(pop: np.ndarray, n_knots: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gene values − the middle: (N, knots) lateral, (N, knots) pressure, (N, 2) end runs."""
    n = pop.shape[0]
    w = 1 << np.arange(_BITS - 1, -1, -1)
    vals = (pop.reshape(n, -1, _BITS) * w).sum(axis=2) - _MID
    return vals[:, :n_knots], vals[:, n_knots:2 * n_knots], vals[:, 2 * n_knots:] + _MID


def _seed(n_genes: int) -> np.ndarray:
    """The chromosome of the walk itself (every offset gene in the middle, no end runs)."""
    mid = np.array([(_MID >> (_BITS - 1 - b)) & 1 for b in range(_BITS)], np.uint8)
    g = np.tile(mid, n_genes)
    g[-2 * _BITS:] = 0  # the two end genes: value 0 = no run-on
    return g


def _trajectory(w: _Walk, lat: np.ndarray, dp: np.ndarray, ends: np.ndarray,
                cfg: StrokeGAConfig, stride: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points, angles and pressures of one individual (offsets interpolated between knots)."""
    knots = np.linspace(0.0, 1.0, len(lat))
    t = w.t[::stride]
    step_lat = cfg.walk_ga_lateral_px / _MID
    step_p = cfg.walk_ga_pressure_levels / _MID
    off = np.interp(t, knots, lat * step_lat)
    pres = np.clip(w.pres[::stride] + np.interp(t, knots, dp * step_p), w.lib.pres_min,
                   w.lib.pres_max)
    pts = w.pts[::stride] + w.normal[::stride] * off[:, None]
    ang = w.ang[::stride]
    parts_p, parts_a, parts_s = [pts], [ang], [pres]
    for side, run in ((0, ends[0]), (1, ends[1])):
        if run <= 0 or len(pts) < 2:
            continue
        length = run * cfg.walk_ga_end_step_px
        p0, p1 = (pts[0], pts[1]) if side == 0 else (pts[-1], pts[-2])
        d = p0 - p1
        nd = float(np.linalg.norm(d))
        if nd < 1e-9:
            continue
        k = max(1, int(np.ceil(length)))
        ext = p0 + (d / nd) * np.linspace(length / k, length, k)[:, None]
        e_ang = np.full(k, ang[0] if side == 0 else ang[-1])
        e_pres = np.full(k, pres[0] if side == 0 else pres[-1])
        if side == 0:
            parts_p.insert(0, ext[::-1])
            parts_a.insert(0, e_ang)
            parts_s.insert(0, e_pres[::-1])
        else:
            parts_p.append(ext)
            parts_a.append(e_ang)
            parts_s.append(e_pres)
    return np.vstack(parts_p), np.concatenate(parts_a), np.concatenate(parts_s)


def _render(w: _Walk, pts: np.ndarray, ang: np.ndarray, pres: np.ndarray) -> np.ndarray:
    return fill_stamps(np.zeros(w.mask.shape, np.uint8),
                       w.lib.polygons(pts, ang, pres)).astype(bool)


def _objective(w: _Walk, pop: np.ndarray, cfg: StrokeGAConfig) -> np.ndarray:
    """1 − IoU of each individual's stroke (stamps every ``stride``-th walk point)."""
    lat, dp, ends = _decode(pop, cfg.walk_ga_knots)
    out = np.empty(len(pop))
    for i in range(len(pop)):
        ink = _render(w, *_trajectory(w, lat[i], dp[i], ends[i], cfg, w.stride))
        out[i] = 1.0 - iou(ink, w.mask)
    return out


def _prepare(mask: np.ndarray, base: StrokeResult) -> tuple[_Walk, tuple[int, int]]:
    """The walk in a crop around the stroke (room for the widest stamp and the end runs)."""
    assert base.library is not None
    ys, xs = np.nonzero(mask)
    margin = int(np.ceil(0.65 * base.library.max_size_px)) + 12
    y0, x0 = max(0, ys.min() - margin), max(0, xs.min() - margin)
    y1, x1 = min(mask.shape[0], ys.max() + 1 + margin), min(mask.shape[1], xs.max() + 1 + margin)
    pts = base.points - [x0, y0]
    ang = np.deg2rad(base.angle_deg)
    normal = np.stack([-np.sin(ang), np.cos(ang)], axis=1)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    t = s / s[-1] if s[-1] > 0 else np.zeros(len(pts))
    stride = max(1, len(pts) // 300)
    w = _Walk(pts, ang, np.asarray(base.pressure, float), normal, t, mask[y0:y1, x0:x1],
              base.library, stride)
    return w, (x0, y0)


def refine_walk(mask: np.ndarray, config: StrokeGAConfig | None = None,
                rng: np.random.Generator | None = None,
                start_hint: np.ndarray | None = None,
                walk: StrokeResult | None = None) -> StrokeResult:
    """The skeleton walk of ``mask`` refined by the GA; never below the walk's IoU.

    ``walk``: a walk already computed (``skeleton_plan``), else it is computed here.
    ``other_iou`` of the result is the walk's IoU (the seed's), so the gain is
    ``iou - other_iou``.
    """
    cfg = config or StrokeGAConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    m = np.asarray(mask).astype(bool)
    base = walk if walk is not None else skeleton_plan(m, cfg, start_hint)
    if len(base.points) < 2 or cfg.walk_ga_n_gen == 0:
        return dataclasses.replace(base, other_iou=base.iou, seconds=time.perf_counter() - t0)
    w, (x0, y0) = _prepare(m, base)
    n_genes = 2 * cfg.walk_ga_knots + 2
    seed = _seed(n_genes)
    # the seed individual and its mutants (every bit flipped with probability 1.5 / genes)
    pop = np.repeat(seed[None], cfg.walk_ga_n_ind, axis=0)
    pop[1:] = mutate(pop[1:], 1.5 / n_genes, rng)
    obj = _objective(w, pop, cfg)
    history = [float(obj.min())]
    n_sel = max(2, int(round(cfg.walk_ga_n_ind * cfg.p_s)))
    p_m = cfg.mutation / pop.shape[1]
    for _ in range(cfg.walk_ga_n_gen):
        fit = ranking(obj, cfg.selective_pressure)
        parents = pop[sus(fit, n_sel, rng)]
        children = mutate(crossover_mp(parents, cfg.p_c, cfg.n_crossover_points, rng), p_m, rng)
        child_obj = _objective(w, children, cfg)
        worst = np.argsort(obj, kind="stable")[::-1][: len(children)]
        pop[worst], obj[worst] = children, child_obj  # the best parents survive
        history.append(float(obj.min()))
    best = pop[int(np.argmin(obj))]
    lat, dp, ends = (v[0] for v in _decode(best[None], cfg.walk_ga_knots))
    pts, ang, pres = _trajectory(w, lat, dp, ends, cfg, 1)
    pts = pts + [x0, y0]
    lib = w.lib
    ink = fill_stamps(np.zeros(m.shape, np.uint8), lib.polygons(pts, ang, pres)).astype(bool)
    score = iou(ink, m)
    secs = time.perf_counter() - t0
    if score <= base.iou:  # the GA found nothing better at full resolution: the walk
        return dataclasses.replace(base, other_iou=base.iou, seconds=secs,
                                   history=np.array(history))
    wpx = lib.width_px(pres)
    return dataclasses.replace(
        base, points=pts, pressure=pres, width_px=wpx, angle_deg=np.rad2deg(ang),
        z_mm=cfg.depth_mm(wpx), ink=ink, image=render_gray(m.shape, lib, pts, ang, pres),
        iou=score, seconds=secs, history=np.array(history), objective=float(obj.min()),
        l_bit=int(pop.shape[1]), n_groups=cfg.walk_ga_knots, source="walk_ga",
        other_iou=base.iou)
