"""Stroke order (thesis §3.1, §3.6): which stroke next, and which way round, to cut pen-up travel.

Three methods, one module each:

- ``"preorder"`` (:mod:`planners.order_preorder`): the thesis's baseline (Fig 3.2): top→down,
  left→right roots, depth-first through the stroke graph with a branch list.
- ``"ce"`` (:mod:`planners.order_ce`): the Cross-Entropy method exactly as in the thesis
  (N = 1000, ρ = 0.05, α = 0.8), over the asymmetric end→start distance of Eqn 3.6 (squared,
  as printed, by default).
- ``"best"`` (default, :mod:`planners.order_best` on :mod:`planners.order_tour`): the order as
  an asymmetric TSP path over stroke ends — greedy start, then local search (Or-opt segment
  moves, and with reversal allowed 2-opt and optimal orientation by dynamic programming),
  iterated with double-bridge kicks within a kick budget (a count, not a clock: the same input
  and seed give the same order on any machine).

Pen-up travel is always reported as the plain (not squared) distance, in px.
The tour is an open path: the pen starts at the first stroke and stops after the last.
This module applies a solver's order to a plan; the solvers work on stroke end points only.
"""

from __future__ import annotations

import time

import numpy as np

from planners.order_best import solve_best
from planners.order_ce import solve_ce
from planners.order_config import METHODS, OrderConfig
from planners.order_preorder import solve_preorder
from planners.order_travel import orient_dp, path_cost, stroke_ends
from planners.types import DrawingPlan, Stroke
from robodraw_core.errors import ConfigError

__all__ = [
    "METHODS",
    "OrderConfig",
    "order_strokes",
    "path_cost",
    "solve_best",
    "solve_ce",
    "solve_preorder",
]


def _solve(plan: DrawingPlan, method: str, allow_reverse: bool, rng: np.random.Generator,
           cfg: OrderConfig) -> tuple[np.ndarray, np.ndarray, dict[str, float | str | int]]:
    """Order, flips and the solver's own figures for ``meta["order"]``."""
    strokes = plan.strokes
    starts, ends = stroke_ends(strokes) if strokes else (np.zeros((0, 2)), np.zeros((0, 2)))
    info: dict[str, float | str | int] = {}
    if method == "preorder":
        order, flip = solve_preorder(plan, allow_reverse)
    elif method == "ce":
        order, ce_info = solve_ce(starts, ends, rng, cfg)
        info.update({f"ce_{k}": v for k, v in ce_info.items()})
        flip = orient_dp(starts, ends, order) if allow_reverse else np.zeros(len(order), bool)
    else:
        st: dict[str, float | int | bool] = {}
        order, flip = solve_best(starts, ends, allow_reverse, rng, cfg, stats=st)
        info.update({"kicks": int(st.get("kicks", 0)),
                     "kick_budget": int(st.get("kick_budget", 0))})
        if st.get("time_capped"):
            info["time_capped"] = 1
    return order, flip, info


def _rotate_closed(strokes: list[Stroke]) -> list[Stroke]:
    """Start each closed stroke where it is nearest to the previous and next pen positions.

    A closed loop can be drawn from any of its points; the solvers saw its first point only.
    """
    out = list(strokes)
    for k, s in enumerate(out):
        if not s.closed or len(s.points) < 4 or not np.allclose(s.points[0], s.points[-1]):
            continue
        core = s.points[:-1]
        cost = np.zeros(len(core))
        if k > 0:
            cost += np.linalg.norm(core - out[k - 1].end, axis=1)
        if k + 1 < len(out):
            cost += np.linalg.norm(core - out[k + 1].start, axis=1)
        i = int(np.argmin(cost))
        if i == 0:
            continue

        def roll(a: np.ndarray | None, i: int = i) -> np.ndarray | None:
            if a is None:
                return None
            a = np.asarray(a)
            return np.concatenate([a[i:-1], a[:i + 1]])

        z = s.z_mm if np.isscalar(s.z_mm) else roll(np.asarray(s.z_mm))
        out[k] = Stroke(id=s.id, points=roll(s.points), z_mm=z, rotation_deg=roll(s.rotation_deg),
                        pitch_deg=roll(s.pitch_deg), start_node=s.start_node, end_node=s.end_node,
                        closed=True, width_px=s.width_px)
    return out


def _apply_order(plan: DrawingPlan, order: np.ndarray, flip: np.ndarray) -> tuple[DrawingPlan, int]:
    """A copy of ``plan`` with strokes in ``order`` (flipped ones reversed) and node ends,
    elongations renamed to match; also the number of strokes reversed."""
    strokes = plan.strokes
    new_strokes = [strokes[k].reversed() if f else strokes[k] for k, f in zip(order, flip)]
    new_strokes = _rotate_closed(new_strokes)
    flipped = {strokes[k].id for k, f in zip(order, flip) if f}
    out = plan.copy()
    out.strokes = [s for s in new_strokes]
    swap = {"start": "end", "end": "start"}
    for j in out.junctions:
        j.ends = [(sid, swap[w] if sid in flipped else w) for sid, w in j.ends]
    out.elongation_px = {(sid, swap[w] if sid in flipped else w): v
                         for (sid, w), v in plan.elongation_px.items()}
    return out, len(flipped)


def order_strokes(plan: DrawingPlan, method: str = "best", allow_reverse: bool = True,
                  rng: np.random.Generator | None = None,
                  config: OrderConfig | None = None) -> DrawingPlan:
    """A new plan with the strokes in execution order (reversed ones via ``Stroke.reversed``).

    Node ``ends`` are rewritten so that each still names the stroke end that lies there.
    ``meta["order"]`` records the method, the pen-up travel before/after (px and mm) and time.
    """
    if method not in METHODS:
        raise ConfigError(f"order method: expected one of {list(METHODS)}, got {method!r}")
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    t0 = time.perf_counter()
    order, flip, info = _solve(plan, method, allow_reverse, rng, cfg)
    out, n_reversed = _apply_order(plan, order, flip)
    before = plan.pen_up_px()
    after = out.pen_up_px()
    out.meta = dict(plan.meta)
    out.meta["order"] = {
        "method": method, "allow_reverse": allow_reverse, "reversed": n_reversed,
        "pen_up_px_before": round(before, 3), "pen_up_px": round(after, 3),
        "pen_up_mm": round(after / plan.px_per_mm, 3),
        "seconds": round(time.perf_counter() - t0, 4), **info,
    }
    return out
