"""Control-point groups generated from a stroke's skeleton and width (the thesis drew them by hand).

Thesis §6.4 item 1 / Fig 6.12: ``m`` line segments inside the stroke, control points every
``inv`` = 3 px along each, one point per group chosen by the GA. Here the segments come from the
stroke itself: the *spine* (longest skeleton path, spurs trimmed, extended along its end
tangents to the stroke tips) is cut into ``m`` stations; the two end groups run along the spine
from the tip inward (the GA picks where the brush lands and lifts), the interior groups run
across it, as wide as a fraction of the local half-width (distance transform).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import cv2
import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from skimage.morphology import skeletonize

from planners.ground_truth import densify
from robodraw_core.errors import InputError


@dataclass
class ControlGroups:
    """``points[i]`` (n_i, 2) candidate control points of group i (px); ``seed[i]`` the index
    of the one nearest the spine (the sensible initial choice); ``spine`` (S, 2) and
    ``halfwidth`` (S,) the spine samples (1 px apart) and the half-width there."""

    points: list[np.ndarray]
    seed: list[int]
    spine: np.ndarray
    halfwidth: np.ndarray

    @property
    def m(self) -> int:
        return len(self.points)

    @property
    def sizes(self) -> list[int]:
        return [len(p) for p in self.points]


def distance_map(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance (px) of each ink pixel centre to the nearest background pixel centre."""
    m = np.pad(mask.astype(np.uint8), 1)
    return cv2.distanceTransform(m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]


def _longest_skeleton_path(mask: np.ndarray, dist: np.ndarray | None = None,
                           spur_min: float = 0.0) -> tuple[np.ndarray, list[np.ndarray]]:
    """Pixel path (P, 2) in (x, y) along the longest geodesic of the largest skeleton component,
    and the tips of the excursions spliced into it.

    With ``spur_min`` > 0, every side branch of the skeleton longer than ``spur_min`` × the
    half-width where it leaves the path (the shoulder of a turning stroke, a pressed bulge) is
    visited out and back, as a calligrapher presses the brush into a corner; branches within
    a half-width of the path ends are left to the end groups.
    """
    sk = skeletonize(mask)
    ys, xs = np.nonzero(sk)
    n = len(xs)
    if n < 2:
        return np.stack([xs, ys], axis=1).astype(float), []
    g = _pixel_graph(sk, ys, xs)
    ncomp, labels = connected_components(g, directed=False)
    keep = np.bincount(labels).argmax()
    start = int(np.nonzero(labels == keep)[0][0])
    d0 = dijkstra(g, directed=False, indices=start)
    d0[~np.isfinite(d0)] = -1
    a = int(d0.argmax())
    da, pred = dijkstra(g, directed=False, indices=a, return_predecessors=True)
    da[~np.isfinite(da)] = -1
    b = int(da.argmax())
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path = np.array(path[::-1])
    tips: list[np.ndarray] = []
    if spur_min > 0 and dist is not None and len(path) > 4:
        path, tips = _splice_excursions(g, path, xs, ys, dist, spur_min)
    return np.stack([xs[path], ys[path]], axis=1).astype(float), tips


def _pixel_graph(sk: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> csr_matrix:
    """The skeleton's 8-connected pixels as a sparse graph weighted by step length."""
    n = len(xs)
    idx = -np.ones(sk.shape, np.int64)
    idx[ys, xs] = np.arange(n)
    rows, cols, wts = [], [], []
    h, w = sk.shape
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        y2, x2 = ys + dy, xs + dx
        ok = (y2 >= 0) & (y2 < h) & (x2 >= 0) & (x2 < w)
        j = np.full(n, -1)
        j[ok] = idx[y2[ok], x2[ok]]
        ok = j >= 0
        rows.append(np.nonzero(ok)[0])
        cols.append(j[ok])
        wts.append(np.full(ok.sum(), np.hypot(dx, dy)))
    r, c, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
    return coo_matrix((wt, (r, c)), shape=(n, n)).tocsr()


def _splice_excursions(g: csr_matrix, path: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                       dist: np.ndarray, spur_min: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """``path`` with an out-and-back visit of every side branch longer than ``spur_min`` × the
    local half-width spliced in, and the tips those visits reach."""
    n = len(xs)
    tips: list[np.ndarray] = []
    on_path = np.zeros(n, bool)
    on_path[path] = True
    db, pb, src = dijkstra(g, directed=False, indices=path, min_only=True,
                           return_predecessors=True)
    pos = {int(v): i for i, v in enumerate(path)}
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs[path]), np.diff(ys[path])))])
    hw_path = dist[ys[path], xs[path]]
    cand = np.nonzero(~on_path & np.isfinite(db) & (src >= 0))[0]
    best: dict[int, int] = {}
    for v in cand:
        a_node = int(src[v])
        if a_node not in best or db[v] > db[best[a_node]]:
            best[a_node] = int(v)
    inserts: list[tuple[int, list[int]]] = []
    for a_node, tip in best.items():
        i = pos[a_node]
        h = float(hw_path[i])
        if db[tip] < spur_min * max(h, 1.0):
            continue
        if arc[i] < h + 2 or arc[-1] - arc[i] < h + 2:
            continue
        route = [tip]
        while route[-1] != a_node:
            route.append(int(pb[route[-1]]))
        route = route[::-1][1:]  # attach → tip, without the attach node
        # go out only as far as a stamp still paints the corner (distance ≥ 0.4 h)
        keep = [v for v in route if dist[ys[v], xs[v]] >= 0.4 * h]
        if len(keep) < 2:
            continue
        inserts.append((i, keep + keep[-2::-1]))
        tips.append(np.array([xs[keep[-1]], ys[keep[-1]]], float))
    for i, exc in sorted(inserts, key=lambda t: -t[0]):
        path = np.concatenate([path[: i + 1], np.array(exc, np.int64), path[i:]])
    return path, tips


def _inside(mask: np.ndarray, p: np.ndarray) -> bool:
    x, y = int(round(p[0])), int(round(p[1]))
    return 0 <= y < mask.shape[0] and 0 <= x < mask.shape[1] and bool(mask[y, x])


def _extend_to_tip(mask: np.ndarray, spine: np.ndarray, back: float) -> np.ndarray:
    """Walk from ``spine[-1]`` along the end tangent (over ``back`` px) until leaving the ink."""
    k = int(min(len(spine) - 1, max(2, round(back))))
    d = spine[-1] - spine[-1 - k]
    n = np.linalg.norm(d)
    if n == 0:
        return spine
    d /= n
    ext = []
    p = spine[-1].copy()
    for _ in range(4 * max(mask.shape)):
        q = p + 0.5 * d
        if not _inside(mask, q):
            break
        ext.append(q)
        p = q
    return np.vstack([spine] + ([np.array(ext)] if ext else []))


def stroke_spine(mask: np.ndarray, start_hint: np.ndarray | None = None,
                 spur_min: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spine (S, 2) from tip to tip, 1 px apart, and the half-width (distance) along it.

    The skeleton forks into the corners of a blunt stroke end; those last half-widths are cut
    and replaced by a straight run along the end tangent out to the stroke tip. Direction: from
    the end nearest ``start_hint`` if given, else the calligraphic default — top to bottom, or
    left to right for a mostly horizontal stroke. Also returns the spine indices of the
    excursion tips (``spur_min``, see :func:`_longest_skeleton_path`).
    """
    m = np.asarray(mask).astype(bool)
    if not m.any():
        raise InputError("stroke mask: no ink pixels")
    dist = distance_map(m)
    path, tips = _longest_skeleton_path(m, dist, spur_min)
    if len(path) < 2:  # a dot: use the principal axis of the ink
        ys, xs = np.nonzero(m)
        pts = np.stack([xs, ys], axis=1).astype(float)
        c = pts.mean(axis=0)
        _, _, vt = np.linalg.svd(pts - c, full_matrices=False)
        proj = (pts - c) @ vt[0]
        path = np.array([c + proj.min() * vt[0], c + proj.max() * vt[0]])
    spine = densify(path, 1.0)
    if len(spine) >= 5:  # smooth the pixel staircase
        k = 5
        pad = np.vstack([np.repeat(spine[:1], k // 2, 0), spine, np.repeat(spine[-1:], k // 2, 0)])
        ker = np.ones(k) / k
        spine = np.stack([np.convolve(pad[:, 0], ker, "valid"),
                          np.convolve(pad[:, 1], ker, "valid")], 1)
    along = dist[np.clip(np.rint(spine[:, 1]).astype(int), 0, m.shape[0] - 1),
                 np.clip(np.rint(spine[:, 0]).astype(int), 0, m.shape[1] - 1)]
    near = max(2, len(spine) // 4)
    # the half-width near each end: how far the corner fork of the skeleton can reach
    hw_ends = [float(along[:near].max()), float(along[-near:].max())]
    cut0, cut1 = (int(round(h)) for h in hw_ends)
    if len(spine) > cut0 + cut1 + 4:
        spine = spine[cut0: len(spine) - cut1]
    spine = _extend_to_tip(m, spine[::-1], back=max(3.0, hw_ends[0]))[::-1]
    spine = _extend_to_tip(m, spine, back=max(3.0, hw_ends[1]))
    spine = densify(spine, 1.0)
    a, b = spine[0], spine[-1]
    if start_hint is not None:
        hint = np.asarray(start_hint)
        flip = np.linalg.norm(b - hint) < np.linalg.norm(a - hint)
    else:
        d = b - a
        flip = (d[0] < 0) if abs(d[1]) < 0.5 * abs(d[0]) else (d[1] < 0)
    if flip:
        spine = spine[::-1].copy()
    xi = np.clip(np.rint(spine[:, 0]).astype(int), 0, m.shape[1] - 1)
    yi = np.clip(np.rint(spine[:, 1]).astype(int), 0, m.shape[0] - 1)
    hw = np.maximum(dist[yi, xi], 0.5)
    tip_idx = np.array(sorted({int(np.argmin(np.linalg.norm(spine - t, axis=1))) for t in tips}),
                       np.int64)
    return spine, hw, tip_idx


def _points_on_segment(a: np.ndarray, b: np.ndarray, inv: float) -> np.ndarray:
    n = max(1, int(np.floor(np.linalg.norm(b - a) / inv)) + 1)
    t = np.linspace(0.0, 1.0, n) if n > 1 else np.array([0.5])
    return a[None] + t[:, None] * (b - a)[None]


def bernstein_basis(n_points: int, m: int) -> np.ndarray:
    """(n_points, m) Bernstein weights of a degree m-1 Bezier curve at uniform t."""
    t = np.linspace(0.0, 1.0, n_points)[:, None]
    i = np.arange(m)[None]
    c = np.array([comb(m - 1, k) for k in range(m)], float)[None]
    return c * t ** i * (1 - t) ** (m - 1 - i)


def catmull_rom_basis(n_points: int, m: int) -> np.ndarray:
    """(n_points, m) weights of a uniform Catmull-Rom spline (piecewise cubic Bezier) through
    m control points; the curve interpolates them, so the ends are the first and last points."""
    if m == 1:
        return np.ones((n_points, 1))
    u = np.linspace(0.0, m - 1, n_points)
    seg = np.minimum(u.astype(int), m - 2)
    t = u - seg
    w = np.stack([(-t + 2 * t**2 - t**3) / 2, (2 - 5 * t**2 + 3 * t**3) / 2,
                  (t + 4 * t**2 - 3 * t**3) / 2, (-t**2 + t**3) / 2], axis=1)
    basis = np.zeros((n_points, m))
    for k in range(4):
        j = np.clip(seg - 1 + k, 0, m - 1)
        np.add.at(basis, (np.arange(n_points), j), w[:, k])
    return basis


def control_groups(mask: np.ndarray, m: int | None = None, inv: float = 3.0,
                   lateral: float = 0.6, end_reach: float = 2.0, curve: str = "catmull_rom",
                   n_curve_points: int = 200, start_hint: np.ndarray | None = None,
                   max_groups: int = 23, spur_min: float = 0.0) -> ControlGroups:
    """Build ``m`` control-point groups for the stroke ``mask`` (px of that mask).

    ``lateral``: half-length of an interior group as a fraction of the local half-width;
    ``end_reach``: how far (in tip half-widths) the end groups reach inward from the tip;
    ``curve``: with ``"bezier"`` the interior groups sit around the least-squares Bezier control
    polygon of the spine (a global Bezier does not pass through its control points), with
    ``"catmull_rom"`` on the spine itself.
    """
    spine, hw, tip_idx = stroke_spine(mask, start_hint, spur_min)
    s_len = len(spine) - 1
    if m is None:
        m = int(np.clip(round(s_len / max(2.0 * float(np.median(hw)), 6.0)) + 2, 4, max_groups))
    m = int(max(2, m))
    tip_hw = [float(np.max(hw[: max(2, int(3 * hw[0]))])),
              float(np.max(hw[-max(2, int(3 * hw[-1])):]))]
    reach = [min(end_reach * h + 1.0, 0.4 * s_len) for h in tip_hw]
    tang = np.gradient(spine, axis=0)
    tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-9)
    normal = np.stack([-tang[:, 1], tang[:, 0]], axis=1)
    points: list[np.ndarray] = []
    seed: list[int] = []
    # end groups: along the spine from the tip inward; seed where a template of the local width fits
    for end in (0, 1):
        r = reach[end]
        idx = np.arange(0, int(np.ceil(r)) + 1)
        idx = idx if end == 0 else s_len - idx
        idx = np.clip(idx, 0, s_len)
        seg = spine[idx]
        pts = densify(seg, inv) if len(seg) > 1 else seg
        want = min(tip_hw[end], r)
        d = np.linalg.norm(pts - spine[0 if end == 0 else -1], axis=1)
        points.append(pts)
        seed.append(int(np.argmin(np.abs(d - want))))
    s0, s1 = reach[0] * 0.5, s_len - reach[1] * 0.5
    stations = np.linspace(s0, s1, m)[1:-1]
    tip_idx = tip_idx[(tip_idx > s0) & (tip_idx < s1)]
    if len(tip_idx) and curve != "bezier":
        # a station at every excursion tip; drop the regular ones too close to it
        gap = 0.5 * (s1 - s0) / max(m - 1, 1)
        stations = stations[np.min(np.abs(stations[:, None] - tip_idx[None]), axis=1) > gap]
        stations = np.sort(np.concatenate([stations, tip_idx.astype(float)]))
    if curve == "bezier" and m > 2:
        # fit a Bezier to the spine with fixed ends; interior control points are its polygon
        b = bernstein_basis(len(spine), m)
        ends = np.stack([points[0][seed[0]], points[1][seed[1]]])
        rhs = spine - b[:, [0]] * ends[0] - b[:, [-1]] * ends[1]
        inner, *_ = np.linalg.lstsq(b[:, 1:-1], rhs, rcond=None)
        centres = inner
        st_idx = np.clip(np.rint(np.linspace(0, s_len, m)[1:-1]).astype(int), 0, s_len)
    else:
        st_idx = np.clip(np.rint(stations).astype(int), 0, s_len)
        centres = spine[st_idx]
    interior: list[np.ndarray] = []
    interior_seed: list[int] = []
    tip_set = set(int(t) for t in tip_idx)
    for c, i in zip(centres, st_idx):
        a = max(lateral * hw[i], 0.5 * inv)
        if int(i) in tip_set:  # along the excursion: how deep into the corner
            back = spine[max(0, int(i) - int(np.ceil(a))): int(i) + 1]
            pts = densify(back, inv) if len(back) > 1 else back
        else:
            pts = _points_on_segment(c - a * normal[i], c + a * normal[i], inv)
        interior.append(pts)
        interior_seed.append(int(np.argmin(np.linalg.norm(pts - c, axis=1))))
    groups = [points[0]] + interior + [points[1]]
    seeds = [seed[0]] + interior_seed + [seed[1]]
    return ControlGroups(groups, seeds, spine, hw)
