"""The trivial brush plan of a stroke: walk its skeleton, pressing as wide as the ink there.

This is the disc-along-skeleton baseline made executable: one trajectory that visits every
skeleton pixel (side branches out and back, the longest path once), with the footprint at each
point as wide as the stroke (2·distance + 1, the disc the baseline stamps). It needs no search,
and on thick, blunt brush strokes it is hard to beat; ``planners.stroke_ga.plan_stroke``
returns whichever of it and the GA's plan paints the stroke better, and says which.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
from skimage.morphology import skeletonize

from planners.brush_templates import render_gray
from planners.stroke_config import StrokeGAConfig
from planners.stroke_polish import best_width_offset
from planners.stroke_result import StrokeResult, iou
from robodraw_core.errors import InputError

_NB = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def _bfs(adj: dict[int, list[int]], src: int) -> tuple[dict[int, int], dict[int, int]]:
    dist, parent = {src: 0}, {src: -1}
    frontier = [src]
    while frontier:
        nxt = []
        for a in frontier:
            for b in adj[a]:
                if b not in dist:
                    dist[b] = dist[a] + 1
                    parent[b] = a
                    nxt.append(b)
        frontier = nxt
    return dist, parent


def skeleton_walk(mask: np.ndarray,
                  start_hint: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(points (K, 2) xy, half-width (K,)) of a walk over the largest skeleton component.

    Starts at the end of the longest skeleton path nearest ``start_hint`` (default: the
    calligraphic one, top to bottom, or left to right for a mostly horizontal stroke), visits
    side branches out and back and ends at the path's other end.
    """
    m = np.asarray(mask).astype(bool)
    if m.ndim != 2 or m.sum() < 1:
        raise InputError(f"stroke mask: expected a 2-D image with ink, got shape {m.shape}")
    dist = cv2.distanceTransform(np.pad(m, 1).astype(np.uint8), cv2.DIST_L2,
                                 cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    sk = skeletonize(m)
    ys, xs = np.nonzero(sk)
    if len(ys) == 0:
        y, x = np.unravel_index(int(np.argmax(dist)), dist.shape)
        return np.array([[float(x), float(y)]]), np.array([float(dist[y, x])])
    h, w = m.shape
    idx = {(int(y), int(x)): k for k, (y, x) in enumerate(zip(ys, xs))}
    adj: dict[int, list[int]] = {k: [] for k in range(len(ys))}
    for (y, x), k in idx.items():
        for dy, dx in _NB:
            j = idx.get((y + dy, x + dx))
            if j is not None:
                adj[k].append(j)
    # the largest component, and the two ends of its longest path (double sweep)
    seen: set[int] = set()
    best: list[int] = []
    for k in range(len(ys)):
        if k in seen:
            continue
        comp = list(_bfs(adj, k)[0])
        seen.update(comp)
        if len(comp) > len(best):
            best = comp
    d0, _ = _bfs(adj, best[0])
    a = max(d0, key=lambda k: (d0[k], -k))
    da, _ = _bfs(adj, a)
    b = max(da, key=lambda k: (da[k], -k))
    pa, pb = np.array([xs[a], ys[a]], float), np.array([xs[b], ys[b]], float)
    if start_hint is not None:
        flip = np.linalg.norm(pb - start_hint) < np.linalg.norm(pa - start_hint)
    else:
        dd = pb - pa
        flip = (dd[0] < 0) if abs(dd[1]) < 0.5 * abs(dd[0]) else (dd[1] < 0)
    start, end = (b, a) if flip else (a, b)
    _, parent = _bfs(adj, start)
    main = set()
    k = end
    while k != -1:
        main.add(k)
        k = parent[k]
    children: dict[int, list[int]] = {k: [] for k in parent}
    for k, p in parent.items():
        if p != -1:
            children[p].append(k)
    # Euler walk: side branches first (out and back), the main path's child last (no return)
    order: list[int] = []
    stack: list[tuple[int, int]] = [(start, 0)]
    kids = {k: sorted(c, key=lambda j: (j in main, j)) for k, c in children.items()}
    while stack:
        node, i = stack.pop()
        if i == 0:
            order.append(node)
        c = kids[node]
        if i < len(c):
            stack.append((node, i + 1))
            stack.append((c[i], 0))
        elif stack and node not in main:
            order.append(stack[-1][0])  # back to the parent after a side branch
    pts = np.stack([xs[order], ys[order]], axis=1).astype(float)
    return pts, dist[ys[order], xs[order]].astype(float)


def skeleton_plan(mask: np.ndarray, config: StrokeGAConfig | None = None,
                  start_hint: np.ndarray | None = None) -> StrokeResult:
    """The skeleton walk as a :class:`planners.stroke_result.StrokeResult`
    (``source="skeleton"``), painted with the templates and brush model of ``config``."""
    cfg = config or StrokeGAConfig()
    t0 = time.perf_counter()
    m = np.asarray(mask).astype(bool)
    pts, hw = skeleton_walk(m, start_hint)
    lib = cfg.library(float(2.0 * hw.max() + 4.0))
    if len(pts) > 1:
        g = np.gradient(pts, axis=0)
        ang = np.arctan2(g[:, 1], g[:, 0])
    else:
        ang = np.zeros(1)
    # the footprint as wide as the ink (2 × distance), then the best width offset
    _, pres, ink = best_width_offset(m, lib, pts, ang, hw)
    wpx = lib.width_px(pres)
    return StrokeResult(points=pts, pressure=pres, width_px=wpx, angle_deg=np.rad2deg(ang),
                        z_mm=cfg.depth_mm(wpx), control_points=np.zeros((0, 2)),
                        pressure_genes=np.zeros(0), ink=ink,
                        image=render_gray(m.shape, lib, pts, ang, pres), iou=iou(ink, m),
                        seconds=time.perf_counter() - t0, history=np.zeros(0),
                        objective=float("nan"), terms={}, l_bit=0, n_groups=0,
                        template=lib.kind, library=lib, source="skeleton")
