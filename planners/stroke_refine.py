"""Greedy local search in gene space after the GA (the heuristic step thesis §6.5 proposes).

The GA ends near a good stroke but rarely on it; single-gene moves evaluated as one batch
close most of the rest at little cost. No random draws: the result depends only on its start.
"""

from __future__ import annotations

import numpy as np

from planners.stroke_problem import StrokeProblem


def _moves(idx: np.ndarray, lev: np.ndarray, sizes: np.ndarray,
           n_lev: int) -> list[tuple[int, int]]:
    """Every legal (gene, delta): ±1 control point, ±1/±2 pressure levels (genes >= m)."""
    m = len(idx)
    moves: list[tuple[int, int]] = []
    for g in range(m):
        for d in (-1, 1):
            if 0 <= idx[g] + d < sizes[g]:
                moves.append((g, d))
    for j in range(len(lev)):
        for d in (-2, -1, 1, 2):
            if 0 <= lev[j] + d < n_lev:
                moves.append((m + j, d))
    return moves


def _apply(idx: np.ndarray, lev: np.ndarray, g: int, d: int) -> None:
    """Add ``d`` to gene ``g`` in place (a group gene if ``g < m``, else a pressure gene)."""
    m = len(idx)
    if g < m:
        idx[g] += d
    else:
        lev[g - m] += d


def refine(prob: StrokeProblem, idx: np.ndarray, lev: np.ndarray,
           rounds: int) -> tuple[np.ndarray, np.ndarray, float, list[float]]:
    """Greedy local search in gene space: every round evaluates all ±1 control-point and
    ±1/±2 pressure-level moves as one batch and takes the best single move, or all improving
    moves at once when that is better still. Returns genes, objective and its trace."""
    idx, lev = idx.copy(), lev.copy()
    cur = float(prob.evaluate_genes(idx[None], lev[None])[0])
    sizes = prob.coding.sizes
    n_lev = prob.coding.n_levels
    trace = [cur]
    for _ in range(rounds):
        moves = _moves(idx, lev, sizes, n_lev)
        if not moves:
            break
        ci = np.repeat(idx[None], len(moves), 0)
        cl = np.repeat(lev[None], len(moves), 0)
        for k, (g, d) in enumerate(moves):
            _apply(ci[k], cl[k], g, d)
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
            _apply(comb_i, comb_l, g, d)
        comb = (float(prob.evaluate_genes(comb_i[None], comb_l[None])[0])
                if len(best_per_gene) > 1 else np.inf)
        if comb < obj[k_best]:
            idx, lev, cur = comb_i, comb_l, comb
        else:
            idx, lev, cur = ci[k_best], cl[k_best], float(obj[k_best])
        trace.append(cur)
    return idx, lev, cur, trace
