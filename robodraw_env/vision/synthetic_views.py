"""Synthetic camera views of a drawn sheet with a known homography, for tests and benchmarks.

A line drawing and the layout's registration marks (rendered by the shared ``marks`` module,
exactly as the simulator prints them) on a sheet lying on a table, seen by a pinhole camera
tilted ~30° from the sheet normal, with blur, sensor noise and a brightness gradient across
the view. All randomness comes from the caller's ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robodraw_env.vision.dlt import apply_homography
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.marks import render_marks


@dataclass
class SyntheticView:
    image: np.ndarray  # uint8 (H, W, 3) RGB camera image
    H_true: np.ndarray  # captured px -> reference px
    layout: SheetLayout
    corners_true: np.ndarray  # (4, 2) where the reference image's TL, TR, BR, BL appear in `image`
    sheet_corners_true: np.ndarray | None = None  # (4, 2) where the sheet's corners appear
    lens: tuple[np.ndarray, np.ndarray] | None = None  # (K, dist) when the view is distorted


def random_line_drawing(rng: np.random.Generator, shape: tuple[int, int] = (580, 580),
                        n_strokes: int = 14, width_px: float = 6.0) -> np.ndarray:
    """Bool ink mask of random smooth strokes (quadratic Béziers) that cross and meet."""
    h, w = shape
    img = np.zeros((h, w), np.uint8)
    margin = 0.08 * min(h, w)
    t = np.linspace(0.0, 1.0, 60)[:, None]
    thick = max(1, int(round(width_px)))
    for _ in range(n_strokes):
        p = rng.uniform([margin, margin], [w - margin, h - margin], size=(3, 2))
        pts = (1 - t) ** 2 * p[0] + 2 * (1 - t) * t * p[1] + t ** 2 * p[2]
        cv2.polylines(img, [np.round(pts * 16).astype(np.int32)], False, 1, thick, cv2.LINE_8,
                      shift=4)
    return img.astype(bool)


def lattice_plan(shape: tuple[int, int] = (580, 580), n: int = 4, mic_radius: float = 3.5):
    """A window-lattice drawing plan: ``n``×``n`` crossings joined by straight strokes.

    Strokes are split at every crossing (as stroke extraction does), so the plan has
    ``n²`` junctions — 4 of degree 2 at the corners, the rest of degree 3 or 4 — like the
    thesis's case 1 (26 junctions). Plain geometry for tests and benchmarks.
    """
    from planners.types import DrawingPlan, Junction, Stroke

    h, w = shape
    xs = np.linspace(0.15 * w, 0.85 * w, n)
    ys = np.linspace(0.15 * h, 0.85 * h, n)
    node_id = {(i, j): i * n + j for i in range(n) for j in range(n)}
    ends: dict[int, list] = {k: [] for k in node_id.values()}
    strokes = []
    for i in range(n):
        for j in range(n):
            for di, dj in ((0, 1), (1, 0)):
                a, b = (i, j), (i + di, j + dj)
                if b not in node_id:
                    continue
                sid = len(strokes)
                pa = np.array([xs[a[1]], ys[a[0]]])
                pb = np.array([xs[b[1]], ys[b[0]]])
                pts = pa + np.linspace(0, 1, 12)[:, None] * (pb - pa)
                strokes.append(Stroke(sid, pts, start_node=node_id[a], end_node=node_id[b]))
                ends[node_id[a]].append((sid, "start"))
                ends[node_id[b]].append((sid, "end"))
    nodes = [Junction(k, [xs[j], ys[i]], mic_radius, "junction", ends[k])
             for (i, j), k in node_id.items()]
    return DrawingPlan(shape, 1 / 0.3, strokes, nodes)


def plan_ink(plan, width_px: float = 6.0, elongate: bool = False) -> np.ndarray:
    """Bool mask of a plan's strokes drawn ``width_px`` wide (round caps), in its image frame."""
    h, w = plan.image_shape
    img = np.zeros((h, w), np.uint8)
    t = max(1, int(round(width_px)))
    polys = ([tr.points for tr in plan.trajectories()] if elongate
             else [s.points for s in plan.strokes])
    for pts in polys:
        cv2.polylines(img, [np.round(np.asarray(pts) * 16).astype(np.int32)], False, 1, t,
                      cv2.LINE_8, shift=4)
    return img.astype(bool)


def sheet_canvas(ink: np.ndarray, layout: SheetLayout, supersample: int = 2
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Ink coverage of the whole sheet at ``supersample``× and the 3×3 map reference px →
    canvas px.

    Pixel centres are integers in both frames, so canvas = s·ref + (s−1)/2 + offset.
    """
    h, w = ink.shape
    s = int(supersample)
    widest = max(layout.sheet_margins_mm or (layout.margin_mm,)) * layout.px_per_mm
    off = int(np.ceil(max(layout.margin_px, widest) * s))
    cw, ch = w * s + 2 * off, h * s + 2 * off
    A = np.array([[s, 0.0, (s - 1) / 2.0 + off], [0.0, s, (s - 1) / 2.0 + off], [0.0, 0.0, 1.0]])
    cov = render_marks(layout, (ch, cw), A)
    big = cv2.resize(ink.astype(np.float32), (w * s, h * s), interpolation=cv2.INTER_LINEAR)
    cov[off:off + h * s, off:off + w * s] = np.maximum(cov[off:off + h * s, off:off + w * s], big)
    return cov, A


def camera_homography(layout: SheetLayout, rng: np.random.Generator, view_size: tuple[int, int],
                      tilt_deg: float, yaw_deg: float, fill: float) -> np.ndarray:
    """Reference px → view px for a pinhole camera tilted ``tilt_deg`` from the sheet normal."""
    w, h = layout.image_size
    ppm = layout.px_per_mm
    t, yaw = np.deg2rad(tilt_deg), np.deg2rad(yaw_deg)
    Rx = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    R = Rx @ Rz
    D = 600.0  # mm, camera to sheet centre
    to_mm = np.array([[1 / ppm, 0, -w / (2 * ppm)], [0, 1 / ppm, -h / (2 * ppm)], [0, 0, 1]])
    P = np.column_stack([R[:, 0], R[:, 1], np.array([0.0, 0.0, D])])
    Hu = P @ to_mm
    q = apply_homography(Hu, layout.sheet_corners_px())
    vw, vh = view_size
    span = q.max(0) - q.min(0)
    f = fill * min(vw / span[0], vh / span[1])
    centre = (q.max(0) + q.min(0)) / 2.0
    slack = np.array([vw, vh]) - f * span
    shift = rng.uniform(-0.4, 0.4, 2) * np.maximum(slack, 0) / 2.0
    S = np.array([[f, 0, vw / 2.0 - 0.5 - f * centre[0] + shift[0]],
                  [0, f, vh / 2.0 - 0.5 - f * centre[1] + shift[1]], [0, 0, 1]])
    return S @ Hu


def _rect_coverage(shape: tuple[int, int], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Exact area coverage of the axis-aligned rectangle ``lo``–``hi`` (x, y) per pixel."""

    def span(n: int, a: float, b: float) -> np.ndarray:
        i = np.arange(n, dtype=np.float64)
        return np.clip(np.minimum(i + 0.5, b) - np.maximum(i - 0.5, a), 0.0, 1.0)

    (x0, y0), (x1, y1) = lo, hi
    return (span(shape[0], y0, y1)[:, None] * span(shape[1], x0, x1)[None]).astype(np.float32)


def _desk_clutter(inside: np.ndarray, rng: np.random.Generator, s: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A real desk: a light table, a sheet that is not cut or lying quite straight (its edges
    wavy by ±0.35 px) and its drop shadow; returns the table colour, the wavy sheet mask and
    the shadow, all in the supersampled view."""
    bh, bw = inside.shape
    table_rgb = np.array([0.70, 0.68, 0.64]) * rng.uniform(0.9, 1.05)
    yy0, xx0 = np.mgrid[0:bh, 0:bw].astype(np.float32)
    lam, amp = rng.uniform(150.0, 400.0, 2) * s, 0.35 * s
    ph = rng.uniform(0, 2 * np.pi, 2)
    mx = xx0 + amp * np.sin(2 * np.pi * yy0 / lam[0] + ph[0])
    my = yy0 + amp * np.sin(2 * np.pi * xx0 / lam[1] + ph[1])
    inside = cv2.remap(inside, mx.astype(np.float32), my.astype(np.float32), cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    d = rng.uniform(3.0, 6.0) * s * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)])
    sh = cv2.warpAffine(inside, np.float32([[1, 0, d[0]], [0, 1, d[1]]]), (bw, bh))
    shadow = cv2.GaussianBlur(sh, (0, 0), 3.0 * s)
    return table_rgb, inside, shadow


def _draw_pen(img: np.ndarray, sheet_corners: np.ndarray, rng: np.random.Generator,
              s: int) -> None:
    """A pen lying across the sheet: a dark bar across a random side, near its middle."""
    q = sheet_corners
    i = int(rng.integers(0, 4))
    p = q[i] + rng.uniform(0.3, 0.7) * (q[(i + 1) % 4] - q[i])
    ang = rng.uniform(0.3, 1.2) + np.arctan2(*(q[(i + 1) % 4] - q[i])[::-1])
    half = np.array([np.cos(ang), np.sin(ang)]) * 70 * s
    cv2.line(img, tuple(np.round((p - half) * 16).astype(int)),
             tuple(np.round((p + half) * 16).astype(int)), (0.12, 0.15, 0.35), int(8 * s),
             cv2.LINE_AA, shift=4)


def _lighting(view_size: tuple[int, int], gradient: float, rng: np.random.Generator
              ) -> np.ndarray:
    """Light over the view: a linear gradient in a random direction plus mild vignetting."""
    vw, vh = view_size
    ang = rng.uniform(0, 2 * np.pi)
    gy, gx = np.mgrid[0:vh, 0:vw].astype(np.float32)
    u = ((gx - vw / 2) * np.cos(ang) + (gy - vh / 2) * np.sin(ang)) / (0.5 * np.hypot(vw, vh))
    light = 1.0 - gradient * (u + 1.0) / 2.0
    r2 = ((gx - vw / 2) ** 2 + (gy - vh / 2) ** 2) / (0.5 * np.hypot(vw, vh)) ** 2
    return light * (1.0 - 0.15 * r2)


def _render_scene(cov: np.ndarray, A: np.ndarray, layout: SheetLayout, Hcb: np.ndarray,
                  big_size: tuple[int, int], s: int, rng: np.random.Generator,
                  clutter: bool, pen_corners: np.ndarray) -> np.ndarray:
    """The sheet (paper, ink and marks) on a wood-grain table in the supersampled view, RGB
    float in [0, 1]; with ``clutter`` the desk's mess (see ``synthetic_view``)."""
    flags = cv2.INTER_LINEAR
    cov_v = cv2.warpPerspective(cov, Hcb, big_size, flags=flags, borderValue=0.0)
    # the sheet: exact area coverage of its rectangle (layout.sheet_corners_px) per canvas pixel
    sc = apply_homography(A, layout.sheet_corners_px())
    ones = _rect_coverage(cov.shape, sc[0], sc[2])
    inside = cv2.warpPerspective(ones, Hcb, big_size, flags=flags, borderValue=0.0)
    paper_rgb = np.array([0.93, 0.92, 0.88]) * rng.uniform(0.95, 1.0)
    ink_rgb = np.array([0.08, 0.08, 0.09]) * rng.uniform(0.8, 1.3)
    table_rgb = np.array([0.45, 0.33, 0.22]) * rng.uniform(0.7, 1.1)
    if clutter:
        table_rgb, inside, shadow = _desk_clutter(inside, rng, s)
    bw, bh = big_size
    yy, xx = np.mgrid[0:bh, 0:bw].astype(np.float32)
    # wood-like table texture: low-frequency stripes
    grain = 1.0 + 0.06 * np.sin(xx / (9.0 * s) + 2.0 * np.sin(yy / (40.0 * s)))
    sheet = paper_rgb[None, None] * (1 - cov_v[..., None]) + ink_rgb[None, None] * cov_v[..., None]
    table = table_rgb[None, None] * grain[..., None]
    if clutter:
        table = table * (1.0 - 0.45 * shadow[..., None])
    img = inside[..., None] * sheet + (1 - inside[..., None]) * table
    if clutter:
        _draw_pen(img, pen_corners, rng, s)
    return img


def _camera_effects(small: np.ndarray, rng: np.random.Generator, view_size: tuple[int, int],
                    gradient: float, blur_sigma: float, k1: float, noise_sigma: float
                    ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
    """Light, blur, lens distortion and sensor noise on the view; the uint8 image and the
    lens model (None without distortion)."""
    vw, vh = view_size
    out = small * _lighting((vw, vh), gradient, rng)[..., None] * 255.0
    if blur_sigma > 0:
        out = cv2.GaussianBlur(out, (0, 0), blur_sigma)
    lens = None
    if k1:
        from robodraw_env.vision.lens import distortion_maps, lens_model

        mx, my = distortion_maps((vw, vh), np.eye(3), k1)
        out = cv2.remap(out.astype(np.float32), mx, my, cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_REPLICATE)
        lens = lens_model((vw, vh), k1)
    out = out + rng.normal(0.0, noise_sigma, out.shape)
    return np.clip(np.round(out), 0, 255).astype(np.uint8), lens


def synthetic_view(ink: np.ndarray, rng: np.random.Generator, layout: SheetLayout | None = None,
                   view_size: tuple[int, int] = (768, 576), tilt_deg: float = 30.0,
                   yaw_deg: float | None = None, fill: float = 0.85, blur_sigma: float = 0.8,
                   noise_sigma: float = 3.0, gradient: float = 0.4, supersample: int = 3,
                   px_per_mm: float = 1 / 0.3, k1: float = 0.0,
                   clutter: bool = False) -> SyntheticView:
    """Render ``ink`` (bool, reference frame) on a sheet, on a table, as a camera sees it.

    ``supersample`` 3 puts the default layout's marks (1/0.3 px/mm) on whole canvas pixels,
    where the shared renderer is exact. ``gradient``: fractional brightness drop across the
    view (0.4 = the dark side gets 60 % of the light of the bright side), in a random
    direction; ``noise_sigma`` in grey levels.
    ``k1``: radial lens distortion (``vision.lens.lens_model``); ``H_true`` then holds for the
    undistorted picture, ``cv2.undistort(image, *view.lens)``. ``clutter``: a light table (low
    edge contrast), the sheet's edges wavy by ±0.35 px (imperfect cut, slight curl), its drop
    shadow, and a pen lying across one edge.
    """
    ink = np.asarray(ink).astype(bool)
    h, w = ink.shape
    if layout is None:
        layout = SheetLayout((w, h), px_per_mm)
    if yaw_deg is None:
        yaw_deg = float(rng.uniform(-6.0, 6.0))
    tilt = float(tilt_deg + rng.uniform(-2.0, 2.0))
    vw, vh = view_size
    s = int(supersample)
    Hrv = camera_homography(layout, rng, view_size, tilt, yaw_deg, fill)
    # render at s× the view, then area-average down: view = (big + 0.5) / s − 0.5
    U = np.array([[s, 0, (s - 1) / 2.0], [0, s, (s - 1) / 2.0], [0, 0, 1]])
    cov, A = sheet_canvas(ink, layout, s)
    Hcb = U @ Hrv @ np.linalg.inv(A)  # canvas -> big view
    pen_corners = apply_homography(U @ Hrv, layout.sheet_corners_px()) if clutter else None
    img = _render_scene(cov, A, layout, Hcb, (vw * s, vh * s), s, rng, clutter, pen_corners)
    small = cv2.resize(img.astype(np.float32), (vw, vh), interpolation=cv2.INTER_AREA)
    image, lens = _camera_effects(small, rng, view_size, gradient, blur_sigma, k1, noise_sigma)
    H_true = np.linalg.inv(Hrv)
    H_true /= H_true[2, 2]
    corners = apply_homography(Hrv, layout.image_corners_px())
    sheet = apply_homography(Hrv, layout.sheet_corners_px())
    return SyntheticView(image=image, H_true=H_true, layout=layout, corners_true=corners,
                         sheet_corners_true=sheet, lens=lens)


def charuco_views(spec, K: np.ndarray, dist: np.ndarray, size: tuple[int, int],
                  rng: np.random.Generator, n: int = 10, noise_sigma: float = 2.0,
                  blur_sigma: float = 0.7) -> list[np.ndarray]:
    """Pictures (uint8 grey) of a ChArUco board (``lens.CharucoSpec``) through a lens (K, dist):
    ``n`` poses tilted up to ~40° at random, rendered exactly through the distortion model."""
    ppm = 6.0
    sx, sy = spec.squares
    pad = int(2 * ppm * spec.square_mm / 10)
    bw, bh = int(round(sx * spec.square_mm * ppm)), int(round(sy * spec.square_mm * ppm))
    board_img = spec.board().generateImage((bw + 2 * pad, bh + 2 * pad),
                                           marginSize=pad).astype(np.float32)
    w, h = size
    uu, vv = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pix = np.stack([uu.ravel(), vv.ravel()], axis=1).reshape(-1, 1, 2)
    und = cv2.undistortPoints(pix, K, dist, P=K).reshape(-1, 2)  # where each pixel looks, pinhole
    to_px = np.array([[ppm, 0, pad], [0, ppm, pad], [0, 0, 1.0]])  # board mm -> board image px
    centre = np.array([sx * spec.square_mm / 2, sy * spec.square_mm / 2, 0.0])
    out = []
    for _ in range(n):
        rvec = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.4, 0.4)])
        R, _ = cv2.Rodrigues(rvec)
        span = max(sx, sy) * spec.square_mm
        Z = K[0, 0] * span / (rng.uniform(0.55, 0.95) * w)
        c = np.array([rng.uniform(-0.2, 0.2) * w, rng.uniform(-0.2, 0.2) * h]) * Z / K[0, 0]
        t = np.array([c[0], c[1], Z]) - R @ centre
        Hb = K @ np.column_stack([R[:, 0], R[:, 1], t])  # board mm -> pinhole px
        M = to_px @ np.linalg.inv(Hb)
        q = np.c_[und, np.ones(len(und))] @ M.T
        mx = (q[:, 0] / q[:, 2]).reshape(h, w).astype(np.float32)
        my = (q[:, 1] / q[:, 2]).reshape(h, w).astype(np.float32)
        img = cv2.remap(board_img, mx, my, cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_CONSTANT, borderValue=150.0)
        if blur_sigma > 0:
            img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
        img = img + rng.normal(0.0, noise_sigma, img.shape)
        out.append(np.clip(np.round(img), 0, 255).astype(np.uint8))
    return out
