"""Vision benchmarks for ``robodraw bench``: rectification accuracy/speed, the GA, assessment speed.

All views are synthetic (``synthetic.py``): a 580×580 line drawing with marks on a sheet, on a
table, tilted ~30°, blurred, noisy, with a brightness gradient; rough corners off by ±20 px.
Times are medians over repeats in this process.
"""

from __future__ import annotations

import time
from dataclasses import replace

import cv2
import numpy as np

from robodraw_env.vision.assess import assess
from robodraw_env.vision.binarize import ink_mask, to_gray
from robodraw_env.vision.dlt import corner_error_px, dlt_homography
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.rectify import RectifyConfig, rectify, warp_to_reference
from robodraw_env.vision.synthetic import (
    lattice_plan,
    plan_ink,
    random_line_drawing,
    synthetic_view,
)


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
    """Baseline: one-level ECC on the raw grey images (what the issue says stops pixels away)."""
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


def run_benchmarks(quick: bool = False) -> dict:
    n = 4 if quick else 12
    ink, views = _views(n)
    h, w = ink.shape
    no_marks = SheetLayout((w, h), 1 / 0.3, use_aruco=False, use_crosses=False)
    out: dict[str, float] = {}

    # rectification from rough corners (no marks used), and from the markers
    errs, secs, errs_m, secs_m, plain = [], [], [], [], []
    cfg = RectifyConfig()
    for v, rough in views:
        t = time.perf_counter()
        r = rectify(v.image, ink, no_marks, rough, "auto", cfg)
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
        e_c.append(corner_error_px(rectify(v.image, ink, no_marks, rough).H, v.H_true,
                                   v.layout.image_corners_px()).max())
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
    out["assess_ms_580"] = round(1000 * float(np.median(ts)), 2)
    out["assess_lattice_iou"] = round(a.iou, 4)
    out["assess_lattice_junctions_connected"] = f"{a.n_connected}/{len(a.junction_connected)}"
    return out
