"""Generic GA operators on binary populations (Chipperfield et al.'s toolbox, as the thesis).

They know nothing of strokes: a population is an (N, l_bit) uint8 array, objectives are
minimised, and every random draw comes from the ``rng`` passed in, in a fixed order, so a run
repeats exactly for a seed.
"""

from __future__ import annotations

import numpy as np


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


def crossover_mp(pop: np.ndarray, p_c: float, n_points: int,
                 rng: np.random.Generator) -> np.ndarray:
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
    """Flip every bit independently with probability ``p_m``."""
    flip = rng.random(pop.shape) < p_m
    return np.where(flip, 1 - pop, pop).astype(np.uint8)
