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
- :func:`plan_stroke` plans by the skeleton walk (``planners.stroke_skeleton``) refined by the
  GA started from it (``planners.stroke_walk_ga``); the GA from scratch runs beside it only
  with ``scratch_ga`` (it never won on the report split), and ``source`` says which won.

Depth: the footprint width (mm) the pressure selects is turned into z with a linear brush
model, ``z = -(width - tip_width_mm) / width_per_mm_depth``; set both from the brush's
width-vs-z calibration (``robodraw calibrate``, thesis Fig 4.14) before executing.

Where the parts live: the settings and their YAML loading in ``planners.stroke_config``, the
chromosome coding and objective in ``planners.stroke_problem``, the operators in
``planners.stroke_ga_ops``, the local search in ``planners.stroke_refine``, the pressure polish
in ``planners.stroke_polish``, the result type in ``planners.stroke_result`` and the conversion
to a ``DrawingPlan`` in ``planners.stroke_plan``. This module runs them, and re-exports the
entry points (``__all__``) so one import serves a caller that only wants a stroke.
"""

from __future__ import annotations

import dataclasses
import time

import cv2
import numpy as np
from skimage.morphology import skeletonize

from planners.brush_templates import fill_stamps, render_gray
from planners.stroke_config import StrokeGAConfig, load_stroke_config
from planners.stroke_ga_ops import crossover_mp, mutate, ranking, sus
from planners.stroke_plan import results_to_plan
from planners.stroke_polish import polish_pressure
from planners.stroke_problem import StrokeProblem, at_resolution, prepare_problem
from planners.stroke_refine import refine
from planners.stroke_result import StrokeResult, iou
from planners.stroke_skeleton import skeleton_plan
from robodraw_core.errors import InputError

__all__ = ["StrokeGAConfig", "StrokeResult", "generate_stroke", "iou", "load_stroke_config",
           "plan_stroke", "results_to_plan"]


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
    k = (int(min(8, np.ceil(cfg.min_work_width_px / max(width, 1e-6))))
         if cfg.min_work_width_px > 0 else 1)
    if k <= 1:
        return _generate(m, cfg, rng, start_hint, t0, float(dist.max()))
    # a thin stroke: work on a k-times larger copy, then scale the trajectory back
    big = np.repeat(np.repeat(m, k, axis=0), k, axis=1)
    hint = None if start_hint is None else np.asarray(start_hint, float) * k + (k - 1) / 2
    r = _generate(big, dataclasses.replace(cfg, px_per_mm=cfg.px_per_mm * k), rng, hint, t0,
                  float(dist.max()) * k)
    return _downscale(r, k, m, t0)


def plan_stroke(mask: np.ndarray, config: StrokeGAConfig | None = None,
                rng: np.random.Generator | None = None,
                start_hint: np.ndarray | None = None) -> StrokeResult:
    """The skeleton walk (``planners.stroke_skeleton``) refined by the GA started from it
    (``refine_walk``, ``source`` ``"walk_ga"``, or ``"skeleton"`` where the GA found nothing
    better); never below the walk, and ``other_iou`` is the walk's own IoU.

    ``config.scratch_ga`` also runs the chapter-6 GA from scratch and returns the better of
    the two (``source`` ``"ga"`` when the GA wins, ``other_iou`` what the other reached): off
    by default, as it costs most of a stroke's time and has not won on the report split.
    ``config.fallback = False`` returns the from-scratch GA's plan alone.
    """
    cfg = config or StrokeGAConfig()
    t0 = time.perf_counter()
    if not cfg.fallback:
        return generate_stroke(mask, cfg, rng, start_hint)
    ga = generate_stroke(mask, cfg, rng, start_hint) if cfg.scratch_ga else None
    sk = skeleton_plan(mask, cfg, start_hint)
    if cfg.refine_walk:  # the GA started from the walk: never below it
        from planners.stroke_walk_ga import refine_walk

        sk = refine_walk(mask, cfg, rng, start_hint, walk=sk)
    if ga is None:
        other = sk.other_iou if sk.other_iou is not None else sk.iou
        return dataclasses.replace(sk, other_iou=other, seconds=time.perf_counter() - t0)
    if ga.iou >= sk.iou:
        return dataclasses.replace(ga, other_iou=sk.iou, seconds=time.perf_counter() - t0)
    # keep the GA's search record beside the plan that beat it
    return dataclasses.replace(sk, other_iou=ga.iou, seconds=time.perf_counter() - t0,
                               history=ga.history, refine_history=ga.refine_history)


def _downscale(r: StrokeResult, k: int, mask: np.ndarray, t0: float) -> StrokeResult:
    """The result of a k-times upsampled stroke in the original pixels (re-rendered there)."""
    lib = r.library
    small = dataclasses.replace(lib, min_size_px=lib.min_size_px / k,
                                max_size_px=lib.max_size_px / k)
    pts = (r.points - (k - 1) / 2) / k
    ang = np.deg2rad(r.angle_deg)
    polys = small.polygons(pts, ang, r.pressure)
    ink = fill_stamps(np.zeros(mask.shape, np.uint8), polys).astype(bool)
    # region terms count pixels (area: k²); the pressure variation counts levels
    terms = {n: (v / k**2 if n.startswith("p") and n != "pressure_variation" else v)
             for n, v in r.terms.items()}
    return dataclasses.replace(
        r, points=pts, width_px=r.width_px / k,
        control_points=(r.control_points - (k - 1) / 2) / k, ink=ink,
        image=render_gray(mask.shape, small, pts, ang, r.pressure), iou=iou(ink, mask),
        objective=r.objective / k**2, history=r.history / k**2,
        refine_history=r.refine_history / k**2, terms=terms, library=small,
        seconds=time.perf_counter() - t0)


def _crop(m: np.ndarray, cfg: StrokeGAConfig, max_dist: float
          ) -> tuple[np.ndarray, tuple[np.integer, np.integer]]:
    """The stroke's bounding box with room for the largest stamp, and its origin (x0, y0);
    padded first so the crop never leaves the array."""
    lib_need = cfg.library(2.0 * max_dist)
    if not cfg.fit_library:
        lib_need = max(cfg.library(), lib_need, key=lambda b: b.max_size_px)
    margin = int(np.ceil(0.65 * lib_need.max_size_px)) + 4
    ys, xs = np.nonzero(m)
    y0, y1 = ys.min() - margin, ys.max() + 1 + margin
    x0, x1 = xs.min() - margin, xs.max() + 1 + margin
    padded = np.pad(m, margin)
    return padded[y0 + margin:y1 + margin, x0 + margin:x1 + margin], (x0, y0)


def _evolve(prob: StrokeProblem, cfg: StrokeGAConfig, rng: np.random.Generator
            ) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """The thesis's GA: ranking, SUS, crossover, mutation, fitness-based reinsertion (the best
    parents survive, so the best objective never worsens). Best genes and objective history."""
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
    return idx[0], lev[0], history


def _generate(m: np.ndarray, cfg: StrokeGAConfig, rng: np.random.Generator,
              start_hint: np.ndarray | None, t0: float, max_dist: float) -> StrokeResult:
    """The GA, then the local search, on a stroke wide enough to work on in its own pixels."""
    crop, (x0, y0) = _crop(m, cfg, max_dist)
    hint = None if start_hint is None else np.asarray(start_hint, float) - [x0, y0]
    prob = prepare_problem(crop, cfg, hint)
    idx, lev, history = _evolve(prob, cfg, rng)
    refine_trace: list[float] = []
    if cfg.refine_rounds > 0:
        fine = at_resolution(prob, crop, cfg, cfg.refine_max_side_px,
                             prob.full_library.n_vertices)
        idx, lev, _, refine_trace = refine(fine, idx, lev, cfg.refine_rounds)
    best_obj = float(prob.evaluate_genes(idx[None], lev[None])[0])
    return _finish(prob, cfg, idx, lev, best_obj, np.array(history), (x0, y0), t0, m,
                   np.array(refine_trace))


def _seed_levels(prob: StrokeProblem, cfg: StrokeGAConfig, idx: np.ndarray) -> np.ndarray:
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


def _initial_population(prob: StrokeProblem, cfg: StrokeGAConfig,
                        rng: np.random.Generator) -> np.ndarray:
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
            lev = np.clip(lev0 + rng.integers(-2, 3, size=lev0.shape), 0,
                          prob.coding.n_levels - 1)
        pop[k] = prob.coding.encode(idx, lev)
    return pop


def _finish(prob: StrokeProblem, cfg: StrokeGAConfig, idx: np.ndarray, lev: np.ndarray,
            best_obj: float, history: np.ndarray, origin: tuple[np.integer, np.integer],
            t0: float, mask: np.ndarray, refine_history: np.ndarray) -> StrokeResult:
    """The found genes rendered at full resolution in the mask's pixels, pressure polished,
    with depth, objective terms and the search record."""
    shape = mask.shape
    idx, lev = idx[None], lev[None]
    pts, ang, pres = prob.trajectory(idx, lev, prob.full_basis, prob.full_pbasis)
    pts, ang, pres = pts[0] + np.array(origin, float), ang[0], pres[0]
    lib = prob.full_library
    ink = fill_stamps(np.zeros(shape, np.uint8), lib.polygons(pts, ang, pres)).astype(bool)
    if cfg.polish_pressure:
        pres, ink = polish_pressure(mask, lib, pts, ang, pres, ink)
    image = render_gray(shape, lib, pts, ang, pres)
    width = lib.width_px(pres)
    ctrl = prob.all_points[prob.offsets + idx[0]] + np.array(origin, float)
    region_terms = prob.regions.terms(prob.render(idx, lev))
    terms = {"p1_inner_unpainted": region_terms[0] / prob.scale**2,
             "p2_outer_unpainted": region_terms[1] / prob.scale**2,
             "p3_skin_painted": region_terms[2] / prob.scale**2,
             "p4_outskin_painted": region_terms[3] / prob.scale**2,
             "pressure_variation": float(np.abs(np.diff(lev[0])).sum())}
    return StrokeResult(points=pts, pressure=pres, width_px=width, angle_deg=np.rad2deg(ang),
                        z_mm=cfg.depth_mm(width), control_points=ctrl,
                        pressure_genes=(lev[0] + cfg.pres_min).astype(float),
                        ink=ink, image=image, iou=iou(ink, mask),
                        seconds=time.perf_counter() - t0, history=history, objective=best_obj,
                        terms={k: round(float(v), 2) for k, v in terms.items()},
                        l_bit=prob.coding.l_bit, n_groups=prob.groups.m, template=lib.kind,
                        refine_rounds=max(0, len(refine_history) - 1), library=lib,
                        refine_history=refine_history)
