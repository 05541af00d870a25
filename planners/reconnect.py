"""Stroke reconnection across a junction (thesis §3.5, Eqn 3.3–3.5).

The thesis compares undirected slopes, ``θ_ij = atan(|m_i - m_j| / (1 + m_i m_j))``. Here the
cut ends carry *outward* unit tangents, and the cross angle of ends i and j is the deflection
a pen would make going in along j and out along i: the angle between ``t_i`` and ``-t_j``.
For two collinear arms this equals the thesis's value (0°), but unlike an undirected slope it
does not mistake the two barbs of an arrow head (parallel, same outward sense) for one line.
"""

from __future__ import annotations

import numpy as np


def cross_angle_matrix(tangents: np.ndarray) -> np.ndarray:
    """Symmetric (n, n) deflection angles in degrees; the diagonal is +inf (no self pairing)."""
    t = np.asarray(tangents, dtype=np.float64).reshape(-1, 2)
    norms = np.linalg.norm(t, axis=1, keepdims=True)
    t = t / np.where(norms > 0, norms, 1.0)
    cos = np.clip(-(t @ t.T), -1.0, 1.0)
    ang = np.degrees(np.arccos(cos))
    np.fill_diagonal(ang, np.inf)
    return ang


def mutual_best_pairs(angles: np.ndarray, theta_thre_deg: float,
                      repeat: bool = True) -> list[tuple[int, int]]:
    """Pairs (i, j), i < j, joined by Eqn 3.5: each is the other's smallest angle, below θ_thre.

    With ``repeat`` the rule is applied again to the ends still unpaired (a junction of six
    arms can hold three continuations); ``repeat=False`` is the single pass of the thesis.
    """
    a = np.array(angles, dtype=np.float64, copy=True)
    n = a.shape[0]
    free = np.ones(n, dtype=bool)
    pairs: list[tuple[int, int]] = []
    while True:
        sub = np.where(free[:, None] & free[None, :], a, np.inf)
        best = np.argmin(sub, axis=1)
        new = []
        for i in range(n):
            if not free[i]:
                continue
            j = int(best[i])
            if i < j and free[j] and best[j] == i and sub[i, j] < theta_thre_deg:
                new.append((i, j))
        if not new:
            break
        for i, j in new:
            free[i] = free[j] = False
        pairs.extend(new)
        if not repeat:
            break
    return sorted(pairs)
