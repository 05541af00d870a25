"""DLT: exact recovery of known homographies, conditioning, and refusal of degenerate input."""

from __future__ import annotations

import numpy as np
import pytest

from robodraw_core.errors import InputError
from robodraw_env.vision.dlt import apply_homography, dlt_homography, dlt_homography_batch


def _random_h(rng: np.random.Generator) -> np.ndarray:
    H = np.eye(3) + rng.normal(0, [[0.1, 0.1, 20], [0.1, 0.1, 20], [2e-4, 2e-4, 0]], (3, 3))
    return H / H[2, 2]


def test_recovers_known_homography_from_exact_points():
    rng = np.random.default_rng(1)
    for _ in range(5):
        H = _random_h(rng)
        src = rng.uniform(0, 600, (9, 2))
        dst = apply_homography(H, src)
        Hs = dlt_homography(src, dst)
        assert np.allclose(Hs, H, atol=1e-8 * np.abs(H).max())


def test_least_squares_with_noise_beats_four_points():
    rng = np.random.default_rng(2)
    H = _random_h(rng)
    src = rng.uniform(0, 600, (40, 2))
    dst = apply_homography(H, src) + rng.normal(0, 0.5, (40, 2))
    probe = np.array([[0, 0], [600, 0], [600, 600], [0, 600.0]])
    err_all = np.abs(apply_homography(dlt_homography(src, dst), probe) - apply_homography(H, probe)).max()
    err_4 = np.abs(apply_homography(dlt_homography(src[:4], dst[:4]), probe) - apply_homography(H, probe)).max()
    assert err_all < 1.0 and err_all < err_4


def test_normalisation_keeps_far_off_coordinates_accurate():
    # coordinates around 1e5 px would ruin an unnormalised DLT's conditioning
    rng = np.random.default_rng(3)
    H = _random_h(rng)
    src = rng.uniform(0, 600, (6, 2)) + 1e5
    T = np.array([[1, 0, -1e5], [0, 1, -1e5], [0, 0, 1.0]])
    dst = apply_homography(H @ T, src)
    assert np.abs(apply_homography(dlt_homography(src, dst), src) - dst).max() < 1e-6


def test_batch_matches_single():
    rng = np.random.default_rng(4)
    dst = np.array([[0, 0], [580, 0], [580, 580], [0, 580.0]])
    src = dst[None] * 0.8 + 100 + rng.normal(0, 5, (7, 4, 2))
    Hb = dlt_homography_batch(src, dst)
    for k in range(7):
        assert np.allclose(Hb[k], dlt_homography(src[k], dst), atol=1e-9)


@pytest.mark.parametrize("src, what", [
    (np.array([[0, 0], [1, 0], [2, 0], [3, 0.0]]), "collinear"),
    (np.array([[0, 0], [1, 0], [1, 1], [1, 1.0]]), "coincide"),
    (np.array([[0, 0], [1, 0], [1, 1.0]]), "at least 4"),
    (np.array([[0, 0], [10, 0], [20, 0], [5, 7.0]]), "collinear"),
])
def test_degenerate_input_is_a_clear_error(src, what):
    dst = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])[: len(src)]
    with pytest.raises(InputError, match=what):
        dlt_homography(src, dst)


def test_shape_errors():
    with pytest.raises(InputError, match="shape"):
        dlt_homography(np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(InputError, match="5 source points but 4"):
        dlt_homography(np.random.default_rng(0).uniform(0, 9, (5, 2)), np.eye(4, 2))
