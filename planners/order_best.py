"""The ``best`` order solver: the order as an open asymmetric TSP path over stroke ends.

Greedy start, local search (Or-opt segment moves; with reversal allowed also 2-opt and optimal
orientation by dynamic programming), then iterated local search with double-bridge kicks
within a kick budget: a count, not a clock, so the same input and seed give the same order on
any machine. Instances of fewer than ten strokes are solved exactly instead, by a dynamic
programme over subsets (Held–Karp, orientations included): 9 strokes take about as long as the
old try-every-order search took on 5, where 7 took seconds (5040 orders, each re-oriented).

Two engines run the same search (see :func:`order_engine`): this module's Python loop over
:class:`planners.order_tour.Tour`, the reference, and :mod:`planners.order_kernel`, the same
moves compiled with numba, which returns the same order, flips and cost and leaves ``rng`` in
the same state (``tests/test_order_kernel.py``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planners.order_config import OrderConfig
from planners.order_tour import Tour, candidate_lists, travel_matrices
from planners.order_travel import greedy_order, orient_dp, path_cost

_EXACT_BELOW = 10
"""Fewer strokes than this: the exact optimum by Held–Karp (2^9 · 9 · 2 states at most)."""


@dataclass
class _Search:
    """State of the iterated local search: the current basin's best and the overall best."""

    cost: float
    tour: list[int]
    flip: list[bool]
    glob_cost: float
    glob_tour: list[int]
    glob_flip: list[bool]
    stall: int = 0
    """Kicks in a row that did not improve the basin's best."""
    fruitless: int = 0
    """Restarts in a row that did not improve the overall best."""
    kicks: int = 0
    capped: bool = False

    @classmethod
    def at(cls, tour: Tour) -> _Search:
        """Search state whose basin and overall best are both the tour as it stands."""
        cost, t, fl = tour.cost(), list(tour.tour), list(tour.flip)
        return cls(cost, t, fl, cost, list(t), list(fl))

    def take_basin(self, tour: Tour) -> None:
        """The tour becomes the basin's best."""
        self.cost, self.tour, self.flip, self.stall = tour.cost(), list(tour.tour), \
            list(tour.flip), 0


def _greedy_start(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool,
                  rng: np.random.Generator,
                  greedy: Callable[[np.ndarray, np.ndarray, bool, int],
                                   tuple[np.ndarray, np.ndarray]] = greedy_order,
                  ) -> tuple[np.ndarray, np.ndarray]:
    """The shortest greedy order from the top-left stroke or one of three random strokes;
    ``greedy``: :func:`planners.order_travel.greedy_order` or its compiled twin."""
    n = len(starts)
    best_o, best_f, best_c = None, None, np.inf
    firsts = {int(np.argmin(starts[:, 1] * 1e6 + starts[:, 0]))}
    firsts |= {int(x) for x in rng.choice(n, size=min(n, 3), replace=False)}
    for f0 in sorted(firsts):
        o, fl = greedy(starts, ends, allow_reverse, f0)
        c = path_cost(starts, ends, o, fl)
        if c < best_c:
            best_o, best_f, best_c = o, fl, c
    assert best_o is not None and best_f is not None
    return best_o, best_f


def _descend(tour: Tour, order: np.ndarray, flip: np.ndarray, starts: np.ndarray,
             ends: np.ndarray, allow_reverse: bool) -> None:
    """Local search from ``order``; with reversal, re-orient optimally and search again."""
    tour.set(order, flip)
    tour.local_search(list(range(tour.m)))
    if allow_reverse:
        o, _ = tour.result()
        tour.set(o, orient_dp(starts, ends, o))
        tour.local_search(list(range(tour.m)))


def _restart(tour: Tour, search: _Search, rng: np.random.Generator) -> None:
    """Leave an exhausted basin: the overall best shaken by a few global double bridges."""
    search.fruitless += 1
    tour.restore(search.glob_tour, search.glob_flip)
    tour.reindex()
    for _k in range(max(3, tour.n // 20)):
        tour.double_bridge(rng, span=tour.m)
    tour.local_search(list(range(tour.m)))
    search.take_basin(tour)


def _kick(tour: Tour, search: _Search, rng: np.random.Generator) -> None:
    """One local double bridge and local search; keep it only if the basin's best improves."""
    tour.mark_clean()
    touched = tour.double_bridge(rng)
    tour.local_search(touched)
    c = tour.cost_against(search.tour, search.flip, search.cost)
    if c < search.cost - 1e-9:
        search.take_basin(tour)
        if search.cost < search.glob_cost - 1e-9:
            search.glob_cost, search.glob_tour, search.glob_flip = \
                search.cost, list(search.tour), list(search.flip)
            search.fruitless = 0
    else:
        tour.restore(search.tour, search.flip)
        search.stall += 1


def _iterated_local_search(tour: Tour, search: _Search, rng: np.random.Generator,
                           cfg: OrderConfig, budget: int, t0: float) -> None:
    """Kick until the budget is spent, the restarts stop paying, or the time cap is hit."""
    stall_limit = min(cfg.max_stall_kicks, cfg.stall_kicks_per_stroke * tour.n)
    while search.kicks < budget:
        if cfg.time_budget_s is not None and time.perf_counter() - t0 > cfg.time_budget_s:
            search.capped = True
            break
        search.kicks += 1
        if search.stall >= stall_limit:
            if search.fruitless >= cfg.restarts_without_gain:
                break
            _restart(tour, search, rng)
            continue
        _kick(tour, search, rng)


def held_karp(starts: np.ndarray, ends: np.ndarray,
              allow_reverse: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """The shortest open path over the strokes (order, flips, plain travel), exactly.

    State: the set of strokes drawn, the last one and its orientation; O(2^n · n² · 4), so
    for small n only. Ties go to the first state found (subsets in increasing order), so the
    result is deterministic.
    """
    n = len(starts)
    nori = 2 if allow_reverse else 1
    pin = np.stack([starts, ends], axis=1)[:, :nori]  # entry point per orientation
    pout = np.stack([ends, starts], axis=1)[:, :nori]  # exit point per orientation
    m = n * nori
    d = np.linalg.norm(pout.reshape(m, 1, 2) - pin.reshape(1, m, 2), axis=2)
    full = 1 << n
    dp = np.full((full, m), np.inf)
    parent = np.full((full, m), -1, dtype=np.int64)
    for k in range(n):
        dp[1 << k, k * nori:(k + 1) * nori] = 0.0
    for mask in range(1, full):
        cur = dp[mask]
        if mask == full - 1 or not np.isfinite(cur).any():
            continue
        tot = cur[:, None] + d
        best = tot.min(axis=0)
        arg = tot.argmin(axis=0)
        for k in range(n):
            if mask >> k & 1:
                continue
            nm = mask | (1 << k)
            sl = slice(k * nori, (k + 1) * nori)
            better = best[sl] < dp[nm, sl]
            if better.any():
                dp[nm, sl] = np.where(better, best[sl], dp[nm, sl])
                parent[nm, sl] = np.where(better, arg[sl], parent[nm, sl])
    state = int(np.argmin(dp[full - 1]))
    cost = float(dp[full - 1, state])
    order, flip = [], []
    mask = full - 1
    while state >= 0:
        k, o = divmod(state, nori)
        order.append(k)
        flip.append(bool(o))
        prev = int(parent[mask, state])
        mask &= ~(1 << k)
        state = prev
    return np.array(order[::-1], np.int64), np.array(flip[::-1], bool), cost


def _exact(tour: Tour, search: _Search, starts: np.ndarray, ends: np.ndarray,
           allow_reverse: bool) -> None:
    """The exact optimum becomes the best where it beats the local search's tour."""
    o, fl, c = held_karp(starts, ends, allow_reverse)
    if c < search.glob_cost - 1e-9:
        search.glob_cost = c
        tour.set(o, fl)
        search.glob_tour, search.glob_flip = list(tour.tour), list(tour.flip)


def _final_orientation(starts: np.ndarray, ends: np.ndarray, order: np.ndarray,
                       flip: np.ndarray, allow_reverse: bool) -> np.ndarray:
    """The DP orientation of the final order where it is strictly shorter."""
    if allow_reverse:
        f2 = orient_dp(starts, ends, order)
        if path_cost(starts, ends, order, f2) < path_cost(starts, ends, order, flip):
            return f2
    return flip


def order_engine(engine: str = "auto") -> str:
    """The engine that runs the ``best`` search: ``"compiled"`` (:mod:`planners.order_kernel`,
    the same search in numba, the same results bit for bit) or ``"python"`` (the reference);
    ``"auto"``: compiled where numba imports, else Python. ``ROBODRAW_ORDER_ENGINE`` overrides
    ``"auto"``."""
    from robodraw_core.engines import pick_engine

    return pick_engine(engine, "ROBODRAW_ORDER_ENGINE", "python", "order engine")


def _solve_compiled(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool,
                    rng: np.random.Generator, cfg: OrderConfig,
                    stats: dict[str, float | int | bool] | None,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_best`'s search in :mod:`planners.order_kernel`: the greedy start and the
    last re-orientation stay here (numpy, as in the reference), all the rest is compiled."""
    from planners.order_kernel import greedy_order as greedy_compiled
    from planners.order_kernel import solve

    n = len(starts)
    starts = np.ascontiguousarray(starts, dtype=np.float64)
    ends = np.ascontiguousarray(ends, dtype=np.float64)
    M = travel_matrices(starts, ends)
    cand = candidate_lists(M, allow_reverse, cfg.neighbours)
    nlen = np.array([len(c) for c in cand], np.int64)
    N = np.zeros((n + 1, max(1, int(nlen.max()))), np.int64)
    for k, c in enumerate(cand):
        N[k, :len(c)] = c
    order, flip = _greedy_start(starts, ends, allow_reverse, rng, greedy_compiled)
    budget = min(cfg.max_kicks, int(round(cfg.kicks_per_stroke * n)))
    stall_limit = min(cfg.max_stall_kicks, cfg.stall_kicks_per_stroke * n)
    g_tour, g_flip, g_cost, kicks = solve(M, N, nlen, starts, ends, order, flip, allow_reverse,
                                          n >= _EXACT_BELOW, budget, stall_limit,
                                          cfg.restarts_without_gain, rng)
    if n < _EXACT_BELOW:  # _exact: the optimum taken as Tour.set takes it (flips by position)
        o, fl, c = held_karp(starts, ends, allow_reverse)
        if c < g_cost - 1e-9:
            g_tour = np.concatenate([[0], o + 1])
            g_flip = np.concatenate([[0], fl.astype(np.int64)])
    if stats is not None:
        stats.update({"kicks": int(kicks), "kick_budget": budget, "time_capped": False})
    i = int(np.flatnonzero(g_tour == 0)[0])  # Tour.result: read from the depot on
    t = np.concatenate([g_tour[i + 1:], g_tour[:i]])
    o, fl = (t - 1).astype(np.int64), g_flip[t].astype(bool)
    return o, _final_orientation(starts, ends, o, fl, allow_reverse)


def solve_best(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool = True,
               rng: np.random.Generator | None = None,
               config: OrderConfig | None = None,
               stats: dict[str, float | int | bool] | None = None,
               engine: str = "auto",
               ) -> tuple[np.ndarray, np.ndarray]:
    """Order and flips minimising plain pen-up travel (open ATSP path over stroke ends).

    Greedy nearest-neighbour start, local search, then iterated local search with
    double-bridge kicks (accepting only improvements) until the kick budget
    (``kicks_per_stroke`` × strokes, at most ``max_kicks``) is spent or
    ``restarts_without_gain`` restarts in a row found nothing better. Everything it does is
    counted, never timed, so the result depends only on the input, the settings and ``rng``
    (unless the optional ``time_budget_s`` cap is set and hit). ``stats``, when given, receives
    the kicks made and whether the time cap ended the search. ``engine``: see
    :func:`order_engine` (both give the same result; a time cap runs the Python engine, whose
    loop reads the clock).
    """
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    n = len(starts)
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, bool)
    if n == 1:
        return np.zeros(1, np.int64), np.zeros(1, bool)
    if cfg.time_budget_s is None and order_engine(engine) == "compiled":
        return _solve_compiled(starts, ends, allow_reverse, rng, cfg, stats)
    t0 = time.perf_counter()
    tour = Tour(starts, ends, allow_reverse, cfg.neighbours)
    _descend(tour, *_greedy_start(starts, ends, allow_reverse, rng), starts, ends, allow_reverse)
    search = _Search.at(tour)
    budget = min(cfg.max_kicks, int(round(cfg.kicks_per_stroke * n)))
    if n >= _EXACT_BELOW:
        _iterated_local_search(tour, search, rng, cfg, budget, t0)
    else:
        _exact(tour, search, starts, ends, allow_reverse)
    if stats is not None:
        stats.update({"kicks": search.kicks, "kick_budget": budget, "time_capped": search.capped})
    tour.load(search.glob_tour, search.glob_flip)
    o, fl = tour.result()
    return o, _final_orientation(starts, ends, o, fl, allow_reverse)
