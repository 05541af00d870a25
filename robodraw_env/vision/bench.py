"""Vision benchmarks for ``robodraw bench``: rectification accuracy/speed by case, the GA, assessment.

All views are synthetic (``synthetic_views.py``), 768 × 576: a sheet on a table, tilted ~30°, blurred,
noisy, with a brightness gradient; rough corners off by ±15 px (±20 px for the GA and the
content-ECC baseline). Cases:

- ``plain_same``: a plain sheet (no marks), a small drawing (a character's 4 strokes), the
  execution identical to the target;
- ``plain_unlike``: the same sheet with executions unlike the target — strokes ×0.5 or ×2 wide,
  broken, their ends moved 2–5 px, the whole drawing offset 1–3 px — cycling through the kinds;
- ``plain_distorted``: radial distortion (k1 = -0.05, ``vision.lens.lens_model``), undistorted
  with the lens before rectification (``_raw_refused`` counts the refusals without it);
- ``plain_cluttered``: a real desk — a light table (low edge contrast), the sheet's drop
  shadow, edges wavy by ±0.35 px (an imperfect cut, a slight curl), a pen across one edge;
- ``*_no_clicks``: the same views with no corners given at all (the sheet's outline found);
- ``rectify_markers_*``: the project's sheet with ArUco markers and crosses (a dense drawing;
  error at the drawing's corners).

Errors, in reference px: at the sheet's four corners (``*_corner_err_px``, the worst of the 4
per view) and the mean over the target's ink pixels (``*_ink_err_px``); medians over views and
the worst view. A refusal (``converged`` false) is counted, not scored. Times are medians in
this process. Seeds: the methods were tuned on drawing seed 3 and views 500–507 (and the tests'
seeds 31, 41–57); these figures use drawing seeds 100+ and views 3000+, unseen while tuning.
"""

from __future__ import annotations

import time
from dataclasses import replace

import cv2
import numpy as np

from robodraw_core.records import Described, FigureSpec
from robodraw_env.vision.assess import assess
from robodraw_env.vision.binarize import ink_mask, to_gray
from robodraw_env.vision.dlt import apply_homography, corner_error_px, dlt_homography
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.rectify import RectifyConfig, rectify, warp_to_reference
from robodraw_env.vision.synthetic_views import (
    lattice_plan,
    plan_ink,
    random_line_drawing,
    synthetic_view,
)

ROUGH_PX = 15.0
UNLIKE = ("width x0.5", "width x2", "breaks", "end offsets", "offset", "width x2 + breaks + offset")


def _views(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    ink = random_line_drawing(rng)
    views = []
    for k in range(n):
        r = np.random.default_rng(1000 + k)
        v = synthetic_view(ink, r)
        rough = v.corners_true + r.uniform(-20.0, 20.0, (4, 2))
        views.append((v, rough))
    return ink, views


def _plain_ecc(v, ink: np.ndarray, rough: np.ndarray) -> float:
    """Baseline: one-level ECC on the raw grey images, which stops pixels away on a plain sheet."""
    h, w = ink.shape
    H0 = dlt_homography(rough, v.layout.image_corners_px())
    tmpl = np.where(ink, 0.0, 255.0).astype(np.float32)
    W = np.linalg.inv(H0).astype(np.float32)
    try:
        _, W = cv2.findTransformECC(tmpl, to_gray(v.image), W, cv2.MOTION_HOMOGRAPHY,
                                    (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-6), None, 5)
        H = np.linalg.inv(W.astype(float))
    except cv2.error:
        H = H0
    return float(corner_error_px(H, v.H_true, v.layout.image_corners_px()).max())


def _strokes(rng: np.random.Generator, n: int = 4, size: int = 580) -> list[np.ndarray]:
    """A character-sized drawing: ``n`` smooth strokes (quadratic Béziers) in the middle."""
    t = np.linspace(0.0, 1.0, 80)[:, None]
    out = []
    for _ in range(n):
        p = rng.uniform(0.25 * size, 0.75 * size, (3, 2))
        out.append((1 - t) ** 2 * p[0] + 2 * (1 - t) * t * p[1] + t ** 2 * p[2])
    return out


def _draw(strokes: list[np.ndarray], width: float, size: int = 580) -> np.ndarray:
    img = np.zeros((size, size), np.uint8)
    for pts in strokes:
        cv2.polylines(img, [np.round(pts * 16).astype(np.int32)], False, 1, max(1, int(round(width))),
                      cv2.LINE_AA, shift=4)
    return img.astype(bool)


def _trim(pts: np.ndarray, a: float, b: float) -> np.ndarray:
    """The stroke with its start moved ``a`` px and its end ``b`` px (> 0 along it: shorter)."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    q = np.linspace(a, s[-1] - b, len(pts))
    return np.c_[np.interp(q, s, pts[:, 0]), np.interp(q, s, pts[:, 1])]


def unlike_execution(strokes: list[np.ndarray], kind: str, rng: np.random.Generator,
                     width: float = 6.0) -> np.ndarray:
    """An execution of ``strokes`` unlike their ``width``-wide target, of one of ``UNLIKE``."""
    w = width * (0.5 if "x0.5" in kind else 2.0 if "x2" in kind else 1.0)
    st = [p.copy() for p in strokes]
    if kind == "end offsets":
        st = [_trim(p, *rng.uniform(-5, 5, 2)) for p in st]
    ex = _draw(st, w)
    if "breaks" in kind:
        for _ in range(6):
            y, x = np.argwhere(ex)[rng.integers(0, int(ex.sum()))]
            ex[max(0, y - 4):y + 4, max(0, x - 4):x + 4] = False
    if "offset" in kind and kind != "end offsets":
        d = rng.uniform(1.0, 3.0) * np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), np.sin(a)])
        M = np.float32([[1, 0, d[0]], [0, 1, d[1]]])
        ex = cv2.warpAffine(ex.astype(np.uint8), M, ex.shape[::-1], flags=cv2.INTER_NEAREST).astype(bool)
    return ex


def _errors(H: np.ndarray, v, layout: SheetLayout, ref_pts: np.ndarray) -> tuple[float, float]:
    corner = float(corner_error_px(H, v.H_true, layout.sheet_corners_px()).max())
    cap = apply_homography(np.linalg.inv(v.H_true), ref_pts)
    ink = float(np.linalg.norm(apply_homography(H, cap) - ref_pts, axis=1).mean())
    return corner, ink


def _summary(out: dict, key: str, rows: list[tuple[float, float, float, bool]]) -> None:
    ok = [r for r in rows if r[3]]
    out[f"{key}_views"] = len(rows)
    out[f"{key}_refused"] = len(rows) - len(ok)
    out[f"{key}_scored"] = len(ok)
    if ok:
        c, i, t = (np.array([r[k] for r in ok]) for k in range(3))
        out[f"{key}_corner_err_px"] = round(float(np.median(c)), 4)
        out[f"{key}_corner_err_px_worst"] = round(float(c.max()), 4)
        out[f"{key}_ink_err_px"] = round(float(np.median(i)), 4)
        out[f"{key}_ink_err_px_worst"] = round(float(i.max()), 4)
        out[f"{key}_ms"] = round(1000 * float(np.median(t)), 1)


def plain_sheet_cases(n: int) -> dict:
    """The plain-sheet cases (same, unlike, distorted) on ``n`` views each."""
    from robodraw_env.vision.lens import Lens

    plain = SheetLayout((580, 580), 1 / 0.3, use_aruco=False, use_crosses=False)
    out: dict = {}
    same, unlike, dist, ecc_same, clut, noclick, clut_noclick = [], [], [], [], [], [], []
    raw_refused = 0
    per_kind: dict[str, list[float]] = {k: [] for k in UNLIKE}
    for k in range(n):
        r = np.random.default_rng(3000 + k)
        strokes = _strokes(np.random.default_rng(100 + k))
        target = _draw(strokes, 6.0)
        ys, xs = np.nonzero(target)
        pts = np.c_[xs, ys].astype(float)
        v = synthetic_view(target, r, layout=plain)
        rough = v.corners_true + r.uniform(-ROUGH_PX, ROUGH_PX, (4, 2))
        res = rectify(v.image, target, plain, rough)
        same.append((*_errors(res.H, v, plain, pts), res.seconds, res.converged))
        noclick.append(_no_clicks(v, target, plain, pts))
        res = rectify(v.image, target, plain, rough, "ecc")
        ecc_same.append((*_errors(res.H, v, plain, pts), res.seconds, True))
        kind = UNLIKE[k % len(UNLIKE)]
        ex = unlike_execution(strokes, kind, r)
        v = synthetic_view(ex, r, layout=plain)
        rough = v.corners_true + r.uniform(-ROUGH_PX, ROUGH_PX, (4, 2))
        res = rectify(v.image, target, plain, rough)
        unlike.append((*_errors(res.H, v, plain, pts), res.seconds, res.converged))
        if res.converged:
            per_kind[kind].append(unlike[-1][0])
        v = synthetic_view(target, r, layout=plain, k1=-0.05)
        rough = v.corners_true + r.uniform(-ROUGH_PX, ROUGH_PX, (4, 2))
        raw_refused += not rectify(v.image, target, plain, rough).converged
        t0 = time.perf_counter()
        und = Lens(*v.lens, (v.image.shape[1], v.image.shape[0])).undistort(v.image)
        t_und = time.perf_counter() - t0
        res = rectify(und, target, plain, rough)
        dist.append((*_errors(res.H, v, plain, pts), res.seconds + t_und, res.converged))
        v = synthetic_view(target, r, layout=plain, clutter=True)
        rough = v.corners_true + r.uniform(-ROUGH_PX, ROUGH_PX, (4, 2))
        res = rectify(v.image, target, plain, rough)
        clut.append((*_errors(res.H, v, plain, pts), res.seconds, res.converged))
        clut_noclick.append(_no_clicks(v, target, plain, pts))
    _summary(out, "plain_same", same)
    _summary(out, "plain_same_content_ecc", ecc_same)
    _summary(out, "plain_unlike", unlike)
    for kind, errs in per_kind.items():
        if errs:
            out[f"plain_unlike_corner_err_px_worst[{kind}]"] = round(max(errs), 4)
    _summary(out, "plain_distorted", dist)
    out["plain_distorted_raw_refused"] = raw_refused
    _summary(out, "plain_cluttered", clut)
    _summary(out, "plain_same_no_clicks", noclick)
    _summary(out, "plain_cluttered_no_clicks", clut_noclick)
    return out


def _no_clicks(v, target: np.ndarray, plain: SheetLayout, pts: np.ndarray) -> tuple[float, float, float, bool]:
    """No corners given: the sheet's outline starts the edge fit (refused when not found)."""
    from robodraw_core.errors import InputError

    try:
        res = rectify(v.image, target, plain)
    except InputError:
        return (float("nan"), float("nan"), 0.0, False)
    return (*_errors(res.H, v, plain, pts), res.seconds, res.converged)


def run_benchmarks(quick: bool = False) -> dict:
    n = 4 if quick else 12
    ink, views = _views(n)
    h, w = ink.shape
    no_marks = SheetLayout((w, h), 1 / 0.3, use_aruco=False, use_crosses=False)
    out: dict[str, float] = {}
    out.update(plain_sheet_cases(6 if quick else 24))

    # content ECC from rough corners (no marks used; method "ecc"), and from the markers
    errs, secs, errs_m, secs_m, plain = [], [], [], [], []
    cfg = RectifyConfig()
    for v, rough in views:
        t = time.perf_counter()
        r = rectify(v.image, ink, no_marks, rough, "ecc", cfg)
        secs.append(time.perf_counter() - t)
        errs.append(corner_error_px(r.H, v.H_true, v.layout.image_corners_px()).max())
        t = time.perf_counter()
        r = rectify(v.image, ink, v.layout, None, "auto", cfg)
        secs_m.append(time.perf_counter() - t)
        errs_m.append(corner_error_px(r.H, v.H_true, v.layout.image_corners_px()).max())
        plain.append(_plain_ecc(v, ink, rough))
    out["rectify_ms_580"] = round(1000 * float(np.median(secs)), 2)
    out["rectify_corner_err_px"] = round(float(np.median(errs)), 4)
    out["rectify_corner_err_px_worst"] = round(float(np.max(errs)), 4)
    out["rectify_markers_ms_580"] = round(1000 * float(np.median(secs_m)), 2)
    out["rectify_markers_corner_err_px"] = round(float(np.median(errs_m)), 4)
    out["rectify_markers_corner_err_px_worst"] = round(float(np.max(errs_m)), 4)
    out["plain_ecc_corner_err_px"] = round(float(np.median(plain)), 3)

    # an execution unlike the target (thicker, with gaps): the marks keep H exact, content cannot
    rng = np.random.default_rng(99)
    thick = cv2.dilate(ink.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    for _ in range(25):
        x, y = rng.integers(50, 530, 2)
        thick[y - 6:y + 6, x - 6:x + 6] = False
    e_m, e_c = [], []
    for k in range(2 if quick else 5):
        r_ = np.random.default_rng(2000 + k)
        v = synthetic_view(thick, r_)
        rough = v.corners_true + r_.uniform(-20.0, 20.0, (4, 2))
        e_m.append(corner_error_px(rectify(v.image, ink, v.layout).H, v.H_true, v.layout.image_corners_px()).max())
        e_c.append(corner_error_px(rectify(v.image, ink, no_marks, rough, "ecc").H, v.H_true,
                                   v.layout.image_corners_px()).max())
    out["rectify_thick_exec_views"] = len(e_m)
    out["rectify_thick_exec_markers_corner_err_px"] = round(float(np.median(e_m)), 4)
    out["rectify_thick_exec_corners_corner_err_px"] = round(float(np.median(e_c)), 4)

    # the thesis GA from the rough corners
    g_secs, g_ratio, g_err = [], [], []
    for k, (v, rough) in enumerate(views[: (2 if quick else 5)]):
        t = time.perf_counter()
        r = rectify(v.image, ink, no_marks, rough, "ga", cfg, np.random.default_rng(k))
        g_secs.append(time.perf_counter() - t)
        g_ratio.append(r.cost / r.initial_cost)
        g_err.append(corner_error_px(r.H, v.H_true, v.layout.image_corners_px()).max())
    out["ga_views"] = len(g_secs)
    out["ga_seconds_580"] = round(float(np.median(g_secs)), 3)
    out["ga_cost_ratio"] = round(float(np.median(g_ratio)), 4)
    out["ga_cost_ratio_worst"] = round(float(np.max(g_ratio)), 4)
    out["ga_corner_err_px"] = round(float(np.median(g_err)), 3)
    thesis_cfg = replace(cfg, ga=replace(cfg.ga, extra_stages=0, first_runs=1, gray_code=False))
    v, rough = views[0]
    r = rectify(v.image, ink, no_marks, rough, "ga", thesis_cfg, np.random.default_rng(0))
    out["ga_thesis_single_run_cost_ratio"] = round(r.cost / r.initial_cost, 4)

    # per-step assessment: warp + ink mask + assess, with H reused, on a 16-junction lattice
    plan = lattice_plan((h, w))
    target = plan_ink(plan, 6.0)
    v = synthetic_view(plan_ink(plan, 7.0), np.random.default_rng(7))
    H = v.H_true
    ts = []
    for _ in range(5 if quick else 25):
        t = time.perf_counter()
        rect = warp_to_reference(v.image, H, (h, w))
        ex = ink_mask(rect)
        a = assess(target, ex, plan)
        ts.append(time.perf_counter() - t)
    out["rectify_views"] = len(views)
    out["assess_repeats"] = len(ts)
    out["assess_ms_580"] = round(1000 * float(np.median(ts)), 2)
    out["assess_lattice_iou"] = round(a.iou, 4)
    out["assess_lattice_junctions_connected"] = f"{a.n_connected}/{len(a.junction_connected)}"
    return out


def _scored(suffix: str):
    """n of a per-case summary figure: the case's views that were not refused."""
    return lambda key, figures: figures.get(key[: -len(suffix)] + "_scored")


_C = "worst of the 4 sheet corners per view, reference px"
_I = "mean over the target's ink per view, reference px"
FIGURES = Described(
    patterns=(
        ("*_corner_err_px_worst[[]*", FigureSpec("worst", "views", None, "px", None, _C)),
        ("rectify_*_corner_err_px_worst", FigureSpec("worst", "views", "rectify_views", "px", None, _C)),
        ("rectify_corner_err_px_worst", FigureSpec("worst", "views", "rectify_views", "px", None, _C)),
        ("rectify_thick_exec_*", FigureSpec("median", "views", "rectify_thick_exec_views", "px", None, _C)),
        ("rectify*_corner_err_px", FigureSpec("median", "views", "rectify_views", "px", None, _C)),
        ("rectify*_ms_580", FigureSpec("median", "views", "rectify_views", "ms")),
        ("plain_ecc_corner_err_px", FigureSpec("median", "views", "rectify_views", "px", None, _C)),
        ("*_corner_err_px_worst", FigureSpec("worst", "views", _scored("_corner_err_px_worst"), "px", None, _C)),
        ("*_corner_err_px", FigureSpec("median", "views", _scored("_corner_err_px"), "px", None, _C)),
        ("*_ink_err_px_worst", FigureSpec("worst", "views", _scored("_ink_err_px_worst"), "px", None, _I)),
        ("*_ink_err_px", FigureSpec("median", "views", _scored("_ink_err_px"), "px", None, _I)),
        ("plain_*_ms", FigureSpec("median", "views", _scored("_ms"), "ms")),
        ("plain_distorted_raw_refused", FigureSpec("count", "views", "plain_distorted_views", "",
                                                   None, "refused without undistorting")),
        ("*_refused", FigureSpec("count", "views", lambda k, f: f.get(k[:-8] + "_views"))),
        ("ga_seconds_580", FigureSpec("median", "views", "ga_views", "s")),
        ("ga_cost_ratio", FigureSpec("median", "views", "ga_views", "x", None, "final / initial objective")),
        ("ga_cost_ratio_worst", FigureSpec("worst", "views", "ga_views", "x", None, "final / initial objective")),
        ("ga_corner_err_px", FigureSpec("median", "views", "ga_views", "px", None, _C)),
        ("ga_thesis_single_run_cost_ratio", FigureSpec("value", "views", 1, "x", None,
                                                       "the thesis's GA configuration, one run")),
        ("assess_ms_580", FigureSpec("median", "repeats", "assess_repeats", "ms", None,
                                     "warp + ink mask + assessment, 16-junction lattice")),
        ("assess_lattice_*", FigureSpec("value", "drawings", 1)),
    ),
    info=("*_views", "*_scored", "assess_repeats"),
)
