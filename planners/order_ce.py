"""The Cross-Entropy order method, exactly as in the thesis (§3.6; N = 1000, ρ = 0.05, α = 0.8).

Strokes keep their given direction; the cost is the asymmetric end→start distance of Eqn 3.6
(squared, as printed, by default). Node 0 of each sampled chain is a free depot (pen off the
sheet), so the tour is an open path.
"""

from __future__ import annotations

import numpy as np

from planners.order_config import OrderConfig


def _depot_distances(starts: np.ndarray, ends: np.ndarray, cfg: OrderConfig) -> np.ndarray:
    """(n+1, n+1) end→start distances with a zero-cost depot as node 0."""
    m = len(starts) + 1
    d = np.zeros((m, m))
    diff = ends[:, None, :] - starts[None, :, :]
    d2 = (diff ** 2).sum(axis=2)
    d[1:, 1:] = d2 if cfg.ce_distance == "squared" else np.sqrt(d2)
    np.fill_diagonal(d, 0.0)
    return d


def _sample_tours(p: np.ndarray, ns: int, rng: np.random.Generator) -> np.ndarray:
    """``ns`` tours from the depot, each next node drawn from P's row among unvisited nodes."""
    m = p.shape[0]
    tours = np.zeros((ns, m), dtype=np.int64)
    unvisited = np.ones((ns, m), dtype=bool)
    unvisited[:, 0] = False
    cur = np.zeros(ns, dtype=np.int64)
    rows = np.arange(ns)
    for step in range(1, m):
        w = p[cur] * unvisited
        tot = w.sum(axis=1, keepdims=True)
        zero = tot[:, 0] <= 0
        if zero.any():  # numerically dead rows: uniform over what is left
            w[zero] = unvisited[zero]
            tot[zero] = w[zero].sum(axis=1, keepdims=True)
        cdf = np.cumsum(w / tot, axis=1)
        u = rng.random((ns, 1))
        nxt = np.minimum((cdf < u).sum(axis=1), m - 1)
        # guard against rounding picking a visited node
        bad = ~unvisited[rows, nxt]
        if bad.any():
            nxt[bad] = np.argmax(unvisited[bad], axis=1)
        tours[:, step] = nxt
        unvisited[rows, nxt] = False
        cur = nxt
    return tours


def _transition_frequencies(elite_tours: np.ndarray, m: int) -> np.ndarray:
    """(m, m) fraction of elite tours that step from node i to node j (back to the depot too)."""
    n_elite = len(elite_tours)
    freq = np.zeros((m, m))
    et = elite_tours
    np.add.at(freq, (et[:, :-1].ravel(), et[:, 1:].ravel()), 1.0)
    np.add.at(freq, (et[:, -1], np.zeros(n_elite, np.int64)), 1.0)
    freq /= n_elite
    return freq


def _converged(gamma_hist: list[float], patience: int) -> bool:
    """γ has not improved on its earlier best over the last ``patience`` iterations."""
    return len(gamma_hist) > patience and \
        min(gamma_hist[-patience:]) >= min(gamma_hist[:-patience]) - 1e-12


def solve_ce(starts: np.ndarray, ends: np.ndarray, rng: np.random.Generator | None = None,
             config: OrderConfig | None = None) -> tuple[np.ndarray, dict[str, float]]:
    """CE over strokes in their given direction; node 0 of the chain is a free depot.

    Each iteration samples ``ce_samples`` tours from a transition matrix P, keeps the best
    ρ-fraction, and smooths P toward their transition frequencies with α.
    """
    cfg = config or OrderConfig()
    rng = rng if rng is not None else np.random.default_rng(0)
    n = len(starts)
    if n <= 1:
        return np.arange(n, dtype=np.int64), {"iterations": 0}
    m = n + 1  # node 0 = depot (pen off the sheet), nodes 1..n = strokes
    d = _depot_distances(starts, ends, cfg)
    p = np.full((m, m), 1.0 / (m - 1))
    np.fill_diagonal(p, 0.0)
    ns = cfg.ce_samples
    n_elite = max(1, int(np.ceil(cfg.ce_rho * ns)))
    best_tour, best_cost = None, np.inf
    gamma_hist: list[float] = []
    it = 0
    while it < cfg.ce_max_iter:
        it += 1
        tours = _sample_tours(p, ns, rng)
        costs = d[tours[:, :-1], tours[:, 1:]].sum(axis=1) + d[tours[:, -1], 0]
        elite = np.argsort(costs, kind="stable")[:n_elite]
        gamma = float(costs[elite[-1]])
        if costs[elite[0]] < best_cost:
            best_cost = float(costs[elite[0]])
            best_tour = tours[elite[0]].copy()
        freq = _transition_frequencies(tours[elite], m)
        p = cfg.ce_alpha * freq + (1.0 - cfg.ce_alpha) * p
        gamma_hist.append(gamma)
        if _converged(gamma_hist, cfg.ce_patience):
            break
    assert best_tour is not None
    order = best_tour[1:] - 1
    return order.astype(np.int64), {"iterations": it, "objective": best_cost}
