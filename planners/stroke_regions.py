"""The four regions of the GA stroke objective (thesis §6.3, Fig 6.9–6.10, Eqn 5.1–5.2).

Inside the sample stroke: the *inner* region is what iterative (topology-preserving) thinning
leaves once it is down to ``R1`` = 35 % of the stroke's area; the *outer* region is the rest
(65 %). Outside: the *skin* is the layer that iterative dilation adds until it holds ``R3`` =
85 % of the stroke's area; everything further out is *out-of-skin*. The objective counts
unpainted inner/outer pixels and painted skin/out-of-skin pixels with weights w1..w4, so it is
an affine function of the painted mask: ``const + sum(painted * cost_map)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from skimage.morphology import thin

from robodraw_core.errors import InputError


@dataclass
class StrokeRegions:
    """Boolean region masks (same shape as the sample stroke) and their cost form."""

    stroke: np.ndarray
    inner: np.ndarray
    outer: np.ndarray
    skin: np.ndarray
    out_skin: np.ndarray

    def cost_map(self, w: tuple[float, float, float, float]) -> tuple[np.ndarray, float]:
        """``(cost, const)`` with objective = const + sum(painted * cost) (Eqn 5.1 + 5.2)."""
        cost = np.zeros(self.stroke.shape, np.float32)
        cost[self.inner] = -w[0]
        cost[self.outer] = -w[1]
        cost[self.skin] = w[2]
        cost[self.out_skin] = w[3]
        const = w[0] * float(self.inner.sum()) + w[1] * float(self.outer.sum())
        return cost, const

    def terms(self, painted: np.ndarray) -> tuple[int, int, int, int]:
        """(p1, p2, p3', p4'): unpainted inner, unpainted outer, painted skin, painted
        out-of-skin."""
        p = painted.astype(bool)
        return (int((self.inner & ~p).sum()), int((self.outer & ~p).sum()),
                int((self.skin & p).sum()), int((self.out_skin & p).sum()))


def inner_by_thinning(mask: np.ndarray, keep: float) -> np.ndarray:
    """Thin ``mask`` one iteration at a time until at most ``keep`` of its area remains.

    Thinning keeps the skeleton, so a thin tail stays in the inner region instead of vanishing
    as it would under plain erosion. Stops early if thinning has converged (a 1-px skeleton).
    """
    area = int(mask.sum())
    cur = mask.astype(bool)
    while cur.sum() > keep * area:
        nxt = thin(cur, max_num_iter=1)
        if nxt.sum() == cur.sum():
            break
        cur = nxt
    return cur


def skin_by_dilation(mask: np.ndarray, added: float) -> np.ndarray:
    """The layer around ``mask`` that Euclidean dilation adds until it is ``added`` × its area."""
    m = mask.astype(np.uint8)
    dist = cv2.distanceTransform(1 - m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    outside = dist[m == 0]
    want = int(round(added * int(m.sum())))
    if want <= 0 or outside.size == 0:
        return np.zeros(mask.shape, bool)
    want = min(want, outside.size)
    t = np.partition(outside, want - 1)[want - 1]
    return (dist <= t) & (m == 0)


def stroke_regions(mask: np.ndarray,
                   ratios: tuple[float, float, float] = (0.35, 0.65, 0.85)) -> StrokeRegions:
    """Split the canvas around a sample stroke into inner / outer / skin / out-of-skin regions.

    ``ratios`` = (R1, R2, R3) of §6.4 item 5: inner area, outer area (R1 + R2 should be 1) and
    the skin's area, all relative to the stroke's area.
    """
    m = np.asarray(mask).astype(bool)
    if m.ndim != 2 or not m.any():
        raise InputError(f"stroke mask: expected a 2-D image with ink, got shape {m.shape} "
                         f"and {int(m.sum())} ink pixels")
    inner = inner_by_thinning(m, ratios[0])
    outer = m & ~inner
    skin = skin_by_dilation(m, ratios[2])
    out_skin = ~m & ~skin
    return StrokeRegions(m, inner, outer, skin, out_skin)
