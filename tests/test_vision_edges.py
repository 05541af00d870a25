"""Plain sheets (no marks): the sheet's edges fix H; executions unlike the target; refusals."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from robodraw_env.vision.dlt import apply_homography, corner_error_px
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.rectify import rectify
from robodraw_env.vision.sheet_edges import fit_sheet_edges
from robodraw_env.vision.synthetic_views import random_line_drawing, synthetic_view

PLAIN = SheetLayout((580, 580), 1 / 0.3, use_aruco=False, use_crosses=False)


@pytest.fixture(scope="module")
def character():
    """A small drawing (4 strokes), as a single character: it barely constrains perspective."""
    return random_line_drawing(np.random.default_rng(31), n_strokes=4)


def sheet_err(H, v) -> float:
    return float(corner_error_px(H, v.H_true, PLAIN.sheet_corners_px()).max())


def ink_err(H, v, ink) -> float:
    ys, xs = np.nonzero(ink)
    ref = np.c_[xs, ys].astype(float)
    cap = apply_homography(np.linalg.inv(v.H_true), ref)
    return float(np.linalg.norm(apply_homography(H, cap) - ref, axis=1).mean())


def test_edge_fit_finds_sheet_corners_subpixel(character):
    v = synthetic_view(character, np.random.default_rng(41), layout=PLAIN)
    rough = v.sheet_corners_true + np.random.default_rng(2).uniform(-15, 15, (4, 2))
    fit = fit_sheet_edges(v.image, rough)
    assert fit.ok, fit.message
    assert np.linalg.norm(fit.corners - v.sheet_corners_true, axis=1).max() < 0.1
    # the reported uncertainty is of the order of the actual error, not far below it
    assert 0.003 < fit.corner_sigma_px.max() < 0.1 and fit.residual_px < 0.2


@pytest.mark.parametrize("seed", [51, 52])
def test_plain_sheet_identical_drawing_from_rough_image_corners(character, seed):
    v = synthetic_view(character, np.random.default_rng(seed), layout=PLAIN, gradient=0.5, noise_sigma=4.0)
    rough = v.corners_true + np.random.default_rng(seed).uniform(-15, 15, (4, 2))
    r = rectify(v.image, character, PLAIN, rough)
    assert r.method == "edges+ecc" and r.converged and r.confidence > 0.5
    assert sheet_err(r.H, v) < 0.3 and ink_err(r.H, v, character) < 0.2
    # content alone (``--method ecc``) is pixels off on such a small drawing: the edges matter
    ecc = rectify(v.image, character, PLAIN, rough, "ecc")
    assert sheet_err(ecc.H, v) > 3 * sheet_err(r.H, v)


def test_plain_sheet_from_rough_sheet_corners(character):
    v = synthetic_view(character, np.random.default_rng(53), layout=PLAIN)
    rough = v.sheet_corners_true + np.random.default_rng(3).uniform(-15, 15, (4, 2))
    r = rectify(v.image, character, PLAIN, sheet_corners=rough, method="edges")
    assert r.method == "edges" and r.converged and sheet_err(r.H, v) < 0.3
    with pytest.raises(Exception, match="not both"):
        rectify(v.image, character, PLAIN, rough, sheet_corners=rough)


def test_execution_unlike_target_does_not_pull_h(character):
    """Twice as wide, broken, and drawn 3 px to the right: the edges keep H, the shift is told."""
    ex = cv2.dilate(character.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    rng = np.random.default_rng(9)
    for _ in range(6):
        y, x = np.argwhere(ex)[rng.integers(0, ex.sum())]
        ex[y - 5:y + 5, x - 5:x + 5] = False
    ex = np.roll(ex, 3, axis=1)
    v = synthetic_view(ex, np.random.default_rng(54), layout=PLAIN)
    rough = v.corners_true + np.random.default_rng(4).uniform(-15, 15, (4, 2))
    r = rectify(v.image, character, PLAIN, rough)
    assert r.converged and sheet_err(r.H, v) < 0.5
    assert r.ink_shift_px > 1.0 and "disagrees with the sheet's edges" in r.message
    ecc = rectify(v.image, character, PLAIN, rough, "ecc")
    assert sheet_err(ecc.H, v) > 1.5  # what content alignment does with such an execution


def test_sheet_cut_off_is_refused_loudly(character, tmp_path, capsys):
    from robodraw.cli import main

    v = synthetic_view(character, np.random.default_rng(55), layout=PLAIN)
    cut = int(v.sheet_corners_true[:, 0].max() - 40)  # the right edge is out of the picture
    img = np.ascontiguousarray(v.image[:, :cut])
    rough = v.corners_true + np.random.default_rng(5).uniform(-15, 15, (4, 2))
    r = rectify(img, character, PLAIN, rough)
    assert not r.converged and r.confidence == 0.0
    assert "right edge" in r.message and r.message.startswith("refused")
    cap, ref = tmp_path / "cap.png", tmp_path / "ref.png"
    cv2.imwrite(str(cap), cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(ref), np.where(character, 0, 255).astype(np.uint8))
    corners = ",".join(f"{x:.1f}" for x in rough.ravel())
    rc = main(["rectify", str(cap), "--reference", str(ref), "--corners", corners, "--json"])
    out = capsys.readouterr()
    assert rc == 1
    d = json.loads(out.out)
    assert d["converged"] is False and d["confidence"] == 0.0
    assert "not trustworthy" in out.err and "right edge" in out.err


def test_cli_plain_sheet_with_sheet_corners(character, tmp_path, capsys):
    from robodraw.cli import main

    v = synthetic_view(character, np.random.default_rng(56), layout=PLAIN)
    cap, ref = tmp_path / "cap.png", tmp_path / "ref.png"
    cv2.imwrite(str(cap), cv2.cvtColor(v.image, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(ref), np.where(character, 0, 255).astype(np.uint8))
    rough = v.sheet_corners_true + np.random.default_rng(6).uniform(-15, 15, (4, 2))
    rc = main(["rectify", str(cap), "--reference", str(ref), "--json",
               "--sheet-corners", ",".join(f"{x:.1f}" for x in rough.ravel())])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["converged"] and d["method"] == "edges+ecc"
    assert sheet_err(np.array(d["H"]), v) < 0.3 and d["residual_px"] < 0.2


def test_lens_distortion_bends_the_edges_until_undistorted(character):
    from robodraw_env.vision.lens import Lens

    v = synthetic_view(character, np.random.default_rng(57), layout=PLAIN, k1=-0.05)
    rough = v.corners_true + np.random.default_rng(7).uniform(-15, 15, (4, 2))
    raw = rectify(v.image, character, PLAIN, rough)
    assert not raw.converged and "not straight" in raw.message
    und = Lens(*v.lens, (768, 576)).undistort(v.image)
    r = rectify(und, character, PLAIN, rough)
    assert r.converged and sheet_err(r.H, v) < 0.3


def test_cluttered_desk_pen_across_an_edge_wavy_sheet(character):
    """A light table, the sheet's shadow, a wavy edge and a pen across one side: the robust
    line fits drop the pen; the corners' σ grows with the waviness, and H still holds."""
    v = synthetic_view(character, np.random.default_rng(58), layout=PLAIN, clutter=True)
    rough = v.corners_true + np.random.default_rng(8).uniform(-15, 15, (4, 2))
    r = rectify(v.image, character, PLAIN, rough)
    assert r.converged and r.method == "edges+ecc"
    assert sheet_err(r.H, v) < 1.5 and ink_err(r.H, v, character) < 0.2
    assert r.corner_sigma_px > 0.1  # the fit says it is less sure than on a clean sheet


def test_no_clicks_on_a_plain_sheet_the_outline_gives_the_corners(character):
    v = synthetic_view(character, np.random.default_rng(59), layout=PLAIN)
    r = rectify(v.image, character, PLAIN)
    assert r.method == "outline+edges+ecc" and r.converged
    assert sheet_err(r.H, v) < 0.3 and ink_err(r.H, v, character) < 0.2


def test_off_centre_drawing_on_an_a4_sheet(character):
    """An A4 sheet (210 × 297 mm) with the 174 mm drawing near its top: the sheet's margins
    differ per side (``sheet_margins_mm``); the edges place the drawing exactly."""
    from dataclasses import replace

    a4 = replace(PLAIN, sheet_margins_mm=(18.0, 40.0, 18.0, 83.0))
    v = synthetic_view(character, np.random.default_rng(60), layout=a4)
    rough = v.corners_true + np.random.default_rng(9).uniform(-15, 15, (4, 2))
    r = rectify(v.image, character, a4, rough)
    assert r.converged and ink_err(r.H, v, character) < 0.2
    assert float(corner_error_px(r.H, v.H_true, a4.sheet_corners_px()).max()) < 0.3
    # assuming the default 25 mm all round puts the edges elsewhere: refused or pixels off
    wrong = rectify(v.image, character, PLAIN, rough)
    assert not wrong.converged or ink_err(wrong.H, v, character) > 5.0
