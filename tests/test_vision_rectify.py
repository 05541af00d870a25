"""Rectification on synthetic camera views with known homographies (blur, noise, uneven light)."""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from robodraw_core.errors import InputError
from robodraw_env.vision.binarize import ink_mask
from robodraw_env.vision.dlt import corner_error_px
from robodraw_env.vision.ga import GAConfig
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.markers import detect_aruco, find_crosses, marker_homography
from robodraw_env.vision.rectify import RectifyConfig, rectify, warp_to_reference
from robodraw_env.vision.synthetic_views import random_line_drawing, synthetic_view

NO_MARKS = SheetLayout((580, 580), 1 / 0.3, use_aruco=False, use_crosses=False)


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(11)
    ink = random_line_drawing(rng)
    views = [synthetic_view(ink, np.random.default_rng(s), gradient=0.5, noise_sigma=4.0)
             for s in (21, 22)]
    return ink, views


def err(H, v) -> float:
    return float(corner_error_px(H, v.H_true, v.layout.image_corners_px()).max())


def test_markers_found_under_perspective(scene):
    ink, views = scene
    for v in views:
        aru = detect_aruco(v.image, v.layout)
        assert sorted(aru.aruco_ids) == [0, 1, 2, 3]
        H, corr, source = marker_homography(v.image, v.layout)
        assert source == "markers" and err(H, v) < 1.5
        crosses = find_crosses(v.image, v.layout, H, search_px=4)
        # the centre cross lies under the drawing; the 8 around it are found, sub-pixel
        assert len(crosses.cross_ids) >= 8
        cap_true = np.c_[crosses.captured, np.ones(len(crosses))] @ v.H_true.T
        resid = np.linalg.norm(cap_true[:, :2] / cap_true[:, 2:] - crosses.reference, axis=1)
        assert np.median(resid) < 0.4


def test_rough_corners_converge_to_subpixel(scene):
    ink, views = scene
    rng = np.random.default_rng(5)
    for v in views:
        rough = v.corners_true + rng.uniform(-20, 20, (4, 2))
        r = rectify(v.image, ink, NO_MARKS, rough, "ecc")
        assert r.method == "corners+ecc" and r.converged
        assert err(r.H, v) < 0.15
        assert r.cost < 0.1 * r.initial_cost
        assert set(json.loads(json.dumps(r.to_dict()))) >= {"H", "method", "cost", "initial_cost", "seconds"}


def test_markers_then_ecc_without_any_clicking(scene):
    ink, views = scene
    v = views[0]
    r = rectify(v.image, ink, v.layout, None, "auto")
    assert r.method == "markers+ecc" and err(r.H, v) < 0.15 and r.n_correspondences == 8
    dlt = rectify(v.image, ink, v.layout, None, "dlt")
    assert dlt.method == "markers" and err(dlt.H, v) < 1.5 and dlt.cost >= r.cost


def test_rectified_image_overlays_the_original(scene):
    ink, views = scene
    v = views[1]
    r = rectify(v.image, ink, v.layout)
    ex = ink_mask(warp_to_reference(v.image, r.H, ink.shape))
    inter = (ex & ink).sum()
    assert inter / (ex | ink).sum() > 0.85


def test_ga_from_rough_corners(scene):
    ink, views = scene
    v = views[0]
    rough = v.corners_true + np.random.default_rng(6).uniform(-20, 20, (4, 2))
    cfg = RectifyConfig(ga=GAConfig(n_ind=40, n_gen=40, extra_stages=2))
    r = rectify(v.image, ink, NO_MARKS, rough, "ga", cfg, np.random.default_rng(0))
    assert r.method == "corners+ga" and r.cost < 0.25 * r.initial_cost


def test_unexecuted_sheet_still_registers_and_content_ecc_falls_back():
    ink = random_line_drawing(np.random.default_rng(11))
    # the marks are on the sheet but the drawing was never executed
    blank = synthetic_view(np.zeros_like(ink), np.random.default_rng(21), gradient=0.5, noise_sigma=4.0)
    r = rectify(blank.image, ink, blank.layout, None, "auto")
    assert r.method == "markers+ecc" and r.converged and err(r.H, blank) < 0.15
    # forcing ECC on the (absent) drawing fails: the markers estimate is kept, and said so
    r = rectify(blank.image, ink, blank.layout, None, "auto", RectifyConfig(ecc_content="drawing"))
    assert not r.converged and "kept the markers estimate" in r.message
    assert r.method == "markers" and err(r.H, blank) < 1.5


def test_thick_broken_execution_does_not_pull_the_marks_estimate():
    ink = random_line_drawing(np.random.default_rng(12))
    ex = cv2.dilate(ink.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    ex[::40] = False  # broken traces every 40 rows
    v = synthetic_view(ex, np.random.default_rng(23), gradient=0.5, noise_sigma=4.0)
    r = rectify(v.image, ink, v.layout)
    assert r.method == "markers+ecc" and err(r.H, v) < 0.15


def test_no_marks_and_no_corners_is_a_clear_error(scene):
    ink, views = scene
    table = np.random.default_rng(0).normal(90, 4, (576, 768)).clip(0, 255).astype(np.uint8)
    with pytest.raises(InputError, match="no sheet outline.*--corners"):
        rectify(table, ink, NO_MARKS)  # nothing to start from: no marks, no sheet, no clicks
    with pytest.raises(InputError, match="4 .x, y. points"):
        rectify(views[0].image, ink, NO_MARKS, np.zeros((3, 2)))
    with pytest.raises(InputError, match="no ink"):
        rectify(views[0].image, np.zeros_like(ink), NO_MARKS, views[0].corners_true)


def test_config_validates():
    from robodraw_core.errors import ConfigError

    with pytest.raises(ConfigError, match="method"):
        RectifyConfig(method="magic")
    with pytest.raises(ConfigError, match="objective"):
        replace(RectifyConfig(), objective="area")


def test_cli_json(scene, tmp_path, capsys):
    from robodraw.cli import main

    ink, views = scene
    v = views[1]
    cap, ref = tmp_path / "cap.png", tmp_path / "ref.png"
    cv2.imwrite(str(cap), cv2.cvtColor(v.image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(ref), np.where(ink, 0, 255).astype(np.uint8))
    corners = ",".join(f"{x:.1f}" for x in (v.corners_true + 7).ravel())
    rc = main(["rectify", str(cap), "--reference", str(ref), "--corners", corners, "--json",
               "--overlay", str(tmp_path / "ov.png"), "--out", str(tmp_path / "r.png")])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert np.array(d["H"]).shape == (3, 3) and d["cost"] <= d["initial_cost"]
    assert err(np.array(d["H"]), v) < 0.15
    ov = cv2.imread(str(tmp_path / "ov.png"))
    assert ov.shape == (580, 580, 3)
    assert main(["rectify", str(cap), "--reference", str(ref), "--corners", "1,2"]) == 2
    assert "expected 8 numbers" in capsys.readouterr().err


def test_global_marks_ecc_agrees_with_per_cross_ecc(scene):
    ink, views = scene
    v = views[1]
    local = rectify(v.image, ink, v.layout)
    glob = rectify(v.image, ink, v.layout, config=RectifyConfig(ecc_marks_global=True))
    assert local.method == glob.method == "markers+ecc"
    assert err(local.H, v) < 0.15 and err(glob.H, v) < 0.15


def test_crosses_alone_from_rough_corners():
    # a sheet with only the robot's crosses (no printed ArUco) and hand-picked rough corners
    ink = random_line_drawing(np.random.default_rng(13))
    lay = SheetLayout((580, 580), 1 / 0.3, use_aruco=False)
    v = synthetic_view(ink, np.random.default_rng(31), layout=lay)
    rough = v.corners_true + np.random.default_rng(3).uniform(-20, 20, (4, 2))
    r = rectify(v.image, ink, lay, rough)
    assert r.method == "crosses+ecc" and err(r.H, v) < 0.15


def test_two_markers_lost_still_registers_or_refuses_cleanly():
    # markers 2 and 3 (bottom) covered: 2 markers on one side fix H badly; the crosses rescue it
    ink = random_line_drawing(np.random.default_rng(14))
    v = synthetic_view(ink, np.random.default_rng(51))
    img = v.image.copy()
    lay = v.layout
    for mid in (2, 3):
        c = lay.aruco_corners_px()[mid]
        cap = np.c_[c, np.ones(4)] @ np.linalg.inv(v.H_true).T
        cap = cap[:, :2] / cap[:, 2:]
        cv2.fillConvexPoly(img, np.round(cap).astype(np.int32), (200, 200, 190))
    assert len(detect_aruco(img, lay).aruco_ids) == 2
    r = rectify(img, ink, lay)
    assert r.method in ("markers+ecc", "crosses+ecc") and err(r.H, v) < 0.3


def test_thesis_objective_is_O_r(scene):
    from robodraw_env.vision.binarize import to_gray
    from robodraw_env.vision.rectify import overlap_cost

    ink, views = scene
    v = views[0]
    ex = ink_mask(warp_to_reference(to_gray(v.image), v.H_true, ink.shape), stroke_px=24.0)
    O_r, R_o = int((ex & ~ink).sum()), int((ink & ~ex).sum())
    assert overlap_cost(v.image, ink, v.H_true, "thesis") == O_r
    assert overlap_cost(v.image, ink, v.H_true, "symmetric") == O_r + R_o
    rough = v.corners_true + np.random.default_rng(8).uniform(-20, 20, (4, 2))
    cfg = RectifyConfig(objective="thesis", ga=GAConfig(n_ind=40, n_gen=30, extra_stages=1))
    r = rectify(v.image, ink, NO_MARKS, rough, "ga", cfg, np.random.default_rng(1))
    assert r.method == "corners+ga" and r.cost < r.initial_cost


def test_thinner_execution_from_rough_corners_is_width_matched():
    ink = random_line_drawing(np.random.default_rng(15))
    thin = cv2.erode(ink.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    v = synthetic_view(thin, np.random.default_rng(61), gradient=0.5, noise_sigma=4.0)
    rough = v.corners_true + np.random.default_rng(4).uniform(-20, 20, (4, 2))
    plain = rectify(v.image, ink, NO_MARKS, rough, "ecc", config=RectifyConfig(ecc_width_match_px=0.0))
    matched = rectify(v.image, ink, NO_MARKS, rough, "ecc")
    assert "matched to the execution" in matched.message
    assert err(matched.H, v) < 0.2 and err(matched.H, v) < err(plain.H, v)
