"""The sim executor's contract: images, ground truth, determinism."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from robodraw_env.executor import Executor
from robodraw_env.sim import SimConfig, SimExecutor, training_config
from tests.sim_helpers import line, plan_of, random_plan


def _run(cfg: SimConfig, plan, reset_seed: int = 1, exec_seed: int = 2):
    ex = SimExecutor(cfg)
    ex.reset(np.random.default_rng(reset_seed))
    return ex.execute(plan, np.random.default_rng(exec_seed))


def test_execution_contract_and_true_homography() -> None:
    plan = random_plan(np.random.default_rng(0), n=8, size=300)
    ex = SimExecutor()
    assert isinstance(ex, Executor)
    ex.reset(np.random.default_rng(3))
    e = ex.execute(plan, np.random.default_rng(4))
    assert e.captured.dtype == np.uint8 and e.captured.shape == (576, 768)
    assert e.ink.dtype == np.float32 and e.ink.shape == (300, 300)
    assert e.ink.min() >= 0.0 and e.ink.max() <= 1.0 and e.ink.max() > 0.5
    assert e.layout.image_size == (300, 300)
    # H_true maps the picture back onto the ink: rectified dark pixels are where the ink is
    rect = cv2.warpPerspective(e.captured, e.H_true, (300, 300), flags=cv2.INTER_LINEAR)
    dark = rect < 0.5 * np.median(rect)
    inked = e.ink > 0.5
    iou = (dark & inked).sum() / max((dark | inked).sum(), 1)
    assert iou > 0.6, iou
    # the ArUco markers' dark borders land where the layout says they are
    for corners in e.layout.aruco_corners_px().values():
        c = np.column_stack([corners, np.ones(4)]) @ np.linalg.inv(e.H_true).T
        c = c[:, :2] / c[:, 2:]
        inner = c + 0.15 * (c.mean(axis=0) - c)  # just inside the marker's black border
        vals = [e.captured[int(round(y)), int(round(x))] for x, y in inner]
        assert np.max(vals) < 0.5 * np.median(e.captured)
    ex.close()


def test_same_seed_same_image_and_different_seed_differs() -> None:
    plan = random_plan(np.random.default_rng(0), n=6, size=240)
    a = _run(SimConfig(), plan, 5, 6)
    b = _run(SimConfig(), plan, 5, 6)
    c = _run(SimConfig(), plan, 7, 6)
    assert np.array_equal(a.captured, b.captured) and np.array_equal(a.ink, b.ink)
    assert not np.array_equal(a.captured, c.captured)
    assert not np.allclose(a.H_true, c.H_true)  # the camera pose is randomised per episode


def test_training_config_returns_reference_frame_picture() -> None:
    plan = plan_of([line(0, (20, 100), (180, 100), -1.2)])
    e = _run(training_config(), plan)
    assert e.captured.shape == (200, 200) and e.captured.dtype == np.uint8
    assert np.allclose(e.H_true, np.eye(3))
    assert np.array_equal(e.captured, np.round(255 * (1 - e.ink)).astype(np.uint8))


def test_coarse_canvas_keeps_reference_shape() -> None:
    plan = plan_of([line(0, (20, 100), (180, 100), -1.2)])
    fine = _run(replace(training_config(), canvas_px_per_mm=None, supersample=2), plan)
    coarse = _run(replace(training_config(), canvas_px_per_mm=1.5, supersample=2), plan)
    assert coarse.ink.shape == fine.ink.shape == (200, 200)
    # same ink, up to resampling
    assert abs(float(coarse.ink.sum()) - float(fine.ink.sum())) < 0.15 * float(fine.ink.sum())


def test_aruco_markers_are_detected_where_h_true_puts_them() -> None:
    from robodraw_env.vision.marks import aruco_dictionary

    plan = random_plan(np.random.default_rng(0), n=10, size=580)
    e = _run(SimConfig(), plan, 11, 12)
    layout = e.layout
    det = cv2.aruco.ArucoDetector(aruco_dictionary(layout.aruco_dictionary),
                                  cv2.aruco.DetectorParameters())
    corners, ids, _ = det.detectMarkers(e.captured)
    assert ids is not None and sorted(ids.ravel().tolist()) == [0, 1, 2, 3]
    to_img = np.linalg.inv(e.H_true)
    for c, mid in zip(corners, ids.ravel()):
        ref = layout.aruco_corners_px()[int(mid)]
        p = np.column_stack([ref, np.ones(4)]) @ to_img.T
        p = p[:, :2] / p[:, 2:]
        assert np.max(np.linalg.norm(c.reshape(4, 2) - p, axis=1)) < 1.5


def test_empty_plan_and_degenerate_strokes() -> None:
    from planners.types import DrawingPlan, Stroke

    ex = SimExecutor()
    ex.reset(np.random.default_rng(0))
    e = ex.execute(DrawingPlan((100, 120), 1 / 0.3, []), np.random.default_rng(0))
    assert e.ink.shape == (100, 120) and e.ink.max() == 0.0 and e.info["end_offset_px"] == []
    dots = DrawingPlan((100, 120), 1 / 0.3, [Stroke(0, [[50, 50]], z_mm=-1.0),
                                            Stroke(1, [[10, 10], [10, 10]], z_mm=-1.0)])
    e = ex.execute(dots, np.random.default_rng(0))
    assert e.ink[50, 50] > 0.5 and e.ink[10, 10] > 0.5  # a dab of the brush where pressed


def test_radial_distortion_moves_the_marks_outward() -> None:
    from robodraw_env.vision.marks import aruco_dictionary

    plan = random_plan(np.random.default_rng(0), n=3, size=300)
    no_rand = replace(SimConfig(), randomize=replace(SimConfig().randomize, enabled=False))
    plain = _run(no_rand, plan)
    distorted = _run(replace(no_rand, camera=replace(no_rand.camera, k1=0.05)), plan)
    assert np.allclose(plain.H_true, distorted.H_true)  # H_true is the pinhole part only
    det = cv2.aruco.ArucoDetector(aruco_dictionary("DICT_4X4_50"), cv2.aruco.DetectorParameters())
    centre = np.array([768 / 2, 576 / 2])

    def radii(img: np.ndarray) -> np.ndarray:
        corners, ids, _ = det.detectMarkers(img)
        assert ids is not None and len(ids) == 4
        order = np.argsort(ids.ravel())
        return np.array([np.linalg.norm(corners[i].reshape(4, 2).mean(0) - centre) for i in order])

    assert np.all(radii(distorted.captured) > radii(plain.captured) + 2.0)


def test_shipped_yaml_is_the_default_config_and_bad_keys_are_named(tmp_path) -> None:
    from pathlib import Path

    import pytest

    from robodraw_core.configio import load_config
    from robodraw_core.errors import ConfigError
    from robodraw_env.sim import load_sim_config

    path = Path(__file__).resolve().parents[1] / "configs" / "sim.yaml"
    assert load_sim_config(path) == SimConfig() == load_config(SimConfig, path)
    nested = tmp_path / "nested.yaml"
    nested.write_text("sim:\n  brush:\n    friction_coeff: 0.3\n", encoding="utf-8")
    assert load_sim_config(nested).brush.friction_coeff == 0.3
    bad = tmp_path / "bad.yaml"
    bad.write_text("brush:\n  stifness_N_m: 3\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="stifness_N_m"):
        load_sim_config(bad)
    bad.write_text("brush:\n  friction_coeff: -1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="friction_coeff"):
        load_sim_config(bad)


def test_non_finite_plan_is_refused_with_the_stroke_named() -> None:
    import pytest

    from robodraw_core.errors import InputError

    bad = plan_of([line(0, (20, 100), (180, 100), -1.0), line(7, (20, 50), (180, 50), -1.0)])
    bad.strokes[1].points[3, 0] = np.nan
    with pytest.raises(InputError, match="stroke 7"):
        SimExecutor().execute(bad, np.random.default_rng(0))


def test_camera_noise_is_gaussian_with_the_configured_spread() -> None:
    from robodraw_env.sim.camera import gaussian_noise

    x = gaussian_noise(np.random.default_rng(0), (400, 500)).astype(np.float64)
    assert abs(x.mean()) < 0.01 and abs(x.std() - 1.0) < 0.01
    assert abs(np.mean(x ** 4) - 3.0) < 0.1  # Gaussian kurtosis, not uniform (1.8)
    assert np.array_equal(x, gaussian_noise(np.random.default_rng(0), (400, 500)))
