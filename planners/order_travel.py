"""Pen-up travel of a candidate stroke order, and the cheap orders every solver builds on.

A stroke is reduced to its start and end point; ``flip[k]`` means stroke ``order[k]`` is drawn
from its end to its start. Travel is the plain distance in px unless asked for squared.
"""

from __future__ import annotations

import numpy as np

from planners.types import Stroke


def stroke_ends(strokes: list[Stroke]) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) start points and (n, 2) end points of ``strokes``."""
    s = np.array([st.start for st in strokes], dtype=np.float64).reshape(-1, 2)
    e = np.array([st.end for st in strokes], dtype=np.float64).reshape(-1, 2)
    return s, e


def path_cost(starts: np.ndarray, ends: np.ndarray, order: np.ndarray,
              flip: np.ndarray | None = None, squared: bool = False) -> float:
    """Pen-up travel of visiting strokes in ``order`` (flip[k] = drawn reversed)."""
    order = np.asarray(order, dtype=np.int64)
    if len(order) < 2:
        return 0.0
    flip = np.zeros(len(order), bool) if flip is None else np.asarray(flip, bool)
    ins = np.where(flip[:, None], ends[order], starts[order])
    outs = np.where(flip[:, None], starts[order], ends[order])
    d2 = ((outs[:-1] - ins[1:]) ** 2).sum(axis=1)
    return float(d2.sum() if squared else np.sqrt(d2).sum())


def pairwise_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) Euclidean distances between two point sets."""
    d = a[:, None, :] - b[None, :, :]
    return np.sqrt((d * d).sum(axis=2))


def orient_dp(starts: np.ndarray, ends: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Optimal orientation of every stroke for a fixed order (2-state dynamic programme)."""
    n = len(order)
    if n == 0:
        return np.zeros(0, bool)
    pin = np.stack([starts[order], ends[order]], axis=1)  # entry point for flip = 0 / 1
    pout = np.stack([ends[order], starts[order]], axis=1)  # exit point for flip = 0 / 1
    cost = np.zeros(2)
    back = np.zeros((n, 2), dtype=np.int64)
    for k in range(1, n):
        # trans[a, b]: from stroke k-1 in state a to stroke k in state b
        trans = np.linalg.norm(pout[k - 1][:, None, :] - pin[k][None, :, :], axis=2)
        tot = cost[:, None] + trans
        back[k] = np.argmin(tot, axis=0)
        cost = tot.min(axis=0)
    flip = np.zeros(n, bool)
    s = int(np.argmin(cost))
    for k in range(n - 1, -1, -1):
        flip[k] = bool(s)
        s = int(back[k, s])
    return flip


def greedy_order(starts: np.ndarray, ends: np.ndarray, allow_reverse: bool,
                 first: int) -> tuple[np.ndarray, np.ndarray]:
    """Nearest-neighbour order and flips from stroke ``first``: the local search's start."""
    n = len(starts)
    left = np.ones(n, bool)
    order = [first]
    flip = [False]
    left[first] = False
    cur = ends[first]
    for _ in range(n - 1):
        idx = np.nonzero(left)[0]
        ds = np.linalg.norm(starts[idx] - cur, axis=1)
        if allow_reverse:
            de = np.linalg.norm(ends[idx] - cur, axis=1)
            ks, ke = int(np.argmin(ds)), int(np.argmin(de))
            if de[ke] < ds[ks]:
                j, f = int(idx[ke]), True
            else:
                j, f = int(idx[ks]), False
        else:
            j, f = int(idx[int(np.argmin(ds))]), False
        order.append(j)
        flip.append(f)
        left[j] = False
        cur = starts[j] if f else ends[j]
    return np.array(order, np.int64), np.array(flip, bool)
