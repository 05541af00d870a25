"""The lens: ChArUco calibration, the profile's intrinsics, undistortion before rectification."""

from __future__ import annotations

import json
from dataclasses import replace

import cv2
import numpy as np
import pytest

from robodraw_core.errors import InputError
from robodraw_env.vision.dlt import corner_error_px
from robodraw_env.vision.lens import CharucoSpec, Lens, calibrate_charuco, lens_from_fields
from robodraw_env.vision.synthetic_views import charuco_views

K_TRUE = np.array([[700.0, 0, 380.0], [0, 700.0, 290.0], [0, 0, 1]])
DIST_TRUE = np.array([-0.25, 0.08, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def frames():
    return charuco_views(CharucoSpec(), K_TRUE, DIST_TRUE, (768, 576), np.random.default_rng(1), n=8)


def test_charuco_calibration_recovers_the_lens(frames):
    cal = calibrate_charuco([(f"f{i}", f) for i, f in enumerate(frames)], CharucoSpec())
    K, d = cal.lens.K, cal.lens.dist
    assert abs(K[0, 0] - 700) < 7 and abs(K[1, 1] - 700) < 7
    assert abs(K[0, 2] - 380) < 5 and abs(K[1, 2] - 290) < 5
    assert abs(d[0] - DIST_TRUE[0]) < 0.02 and abs(d[1] - DIST_TRUE[1]) < 0.05
    assert cal.rms_px < 0.5 and len(cal.frames_used) == 8
    # undistorting a pixel near the corner (inside what the board views covered) lands where
    # the true lens says
    p = np.array([[[100.0, 80.0]]])
    a = cv2.undistortPoints(p, K, d, P=K_TRUE)
    b = cv2.undistortPoints(p, K_TRUE, DIST_TRUE, P=K_TRUE)
    assert np.linalg.norm(a - b) < 1.0


def test_calibration_needs_the_right_board(frames):
    with pytest.raises(InputError, match="usable board pictures"):
        calibrate_charuco([(f"f{i}", f) for i, f in enumerate(frames[:4])],
                          replace(CharucoSpec(), dictionary="DICT_4X4_50"))
    with pytest.raises(InputError, match="marker-mm"):
        CharucoSpec(marker_mm=40.0).board()


def test_cli_calibrate_writes_the_profile_and_rectify_undistorts(frames, tmp_path, capsys):
    from hardware.profile import load_profile
    from robodraw.cli import main

    d = tmp_path / "frames"
    d.mkdir()
    for i, f in enumerate(frames):
        cv2.imwrite(str(d / f"board{i:02d}.png"), f)
    prof = tmp_path / "robot.yaml"
    prof.write_text("name: test-robot\ncamera:\n  source: '0'\n")
    rc = main(["camera", "calibrate", str(d), "--board", "charuco", "--profile", str(prof), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["accepted"] and out["rms_px"] < 0.5
    p = load_profile(prof)
    assert p.name == "test-robot" and p.camera.calibrated_size == (768, 576)
    lens = lens_from_fields(p.camera.camera_matrix, p.camera.dist_coeffs, p.camera.calibrated_size)
    assert lens is not None and abs(lens.K[0, 0] - 700) < 7
    # a refusal leaves the profile as it was
    before = prof.read_text()
    assert main(["camera", "calibrate", str(d), "--profile", str(prof), "--max-rms", "0.001"]) == 1
    assert prof.read_text() == before and "not written" in capsys.readouterr().err


def test_lens_refuses_another_resolution():
    lens = Lens(K_TRUE, DIST_TRUE, (768, 576))
    with pytest.raises(InputError, match="recalibrate"):
        lens.undistort(np.zeros((480, 640), np.uint8))


def test_sim_camera_k1_is_undone_by_its_lens_model():
    """The sim camera's radial distortion (k1) moves the marks by pixels; undistorted with the
    lens it was made with (``vision.lens.lens_model``), H_true holds again."""
    from robodraw_env.sim import SimConfig, SimExecutor
    from robodraw_env.vision.lens import lens_model
    from robodraw_env.vision.rectify import rectify
    from tests.sim_helpers import random_plan

    plan = random_plan(np.random.default_rng(0), n=6, size=580)
    base = replace(SimConfig(), randomize=replace(SimConfig().randomize, enabled=False))
    cfg = replace(base, camera=replace(base.camera, k1=-0.01))
    ex = SimExecutor(cfg)
    ex.reset(np.random.default_rng(3))
    e = ex.execute(plan, np.random.default_rng(4))
    ref = e.ink > 0.5
    corners = e.layout.image_corners_px()
    raw = rectify(e.captured, ref, e.layout)
    size = (e.captured.shape[1], e.captured.shape[0])
    und = rectify(Lens(*lens_model(size, -0.01), size).undistort(e.captured), ref, e.layout)
    err_raw = float(corner_error_px(raw.H, e.H_true, corners).max())
    err_und = float(corner_error_px(und.H, e.H_true, corners).max())
    assert err_raw > 2.0 and raw.residual_px > 0.4  # the distortion shows in the marks' fit
    assert err_und < 0.7 and und.residual_px < 0.15 and err_und < err_raw / 4


def test_cli_board_prints_a_detectable_board(tmp_path, capsys):
    from robodraw.cli import main
    from robodraw_env.vision.lens import detect_charuco

    out = tmp_path / "board.png"
    assert main(["camera", "board", "--out", str(out), "--dpi", "100", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["board_mm"] == [210.0, 150.0]
    obj, img = detect_charuco(cv2.imread(str(out), cv2.IMREAD_GRAYSCALE), CharucoSpec())
    assert len(obj) == (7 - 1) * (5 - 1)  # every inner chessboard corner
