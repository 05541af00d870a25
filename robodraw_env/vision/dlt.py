"""Homography from point correspondences: the normalised DLT (thesis §4.2, Hartley & Zisserman).

Every estimate in the vision package starts here, so degenerate input (fewer than 4 points,
repeated or collinear points) is refused with a clear error instead of a meaningless matrix.
"""

from __future__ import annotations

import numpy as np

from robodraw_core.errors import InputError


def _as_points(p: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 2:
        raise InputError(f"{name}: expected an (N, 2) array of points, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name}: points must be finite")
    return a


def normalising_transform(p: np.ndarray) -> np.ndarray:
    """Hartley's similarity: centroid to the origin, mean distance sqrt(2)."""
    c = p.mean(axis=0)
    d = np.sqrt(((p - c) ** 2).sum(axis=1)).mean()
    s = np.sqrt(2.0) / d if d > 0 else 1.0
    return np.array([[s, 0.0, -s * c[0]], [0.0, s, -s * c[1]], [0.0, 0.0, 1.0]])


def check_configuration(p: np.ndarray, name: str, tol: float = 1e-6) -> None:
    """Refuse point sets that cannot fix a homography: < 4 points, repeats, all (nearly) collinear."""
    n = len(p)
    if n < 4:
        raise InputError(f"{name}: a homography needs at least 4 correspondences, got {n}")
    scale = float(np.ptp(p, axis=0).max()) or 1.0
    dist = np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1)) + np.eye(n) * scale
    if dist.min() <= tol * scale:
        i, j = np.unravel_index(np.argmin(dist), dist.shape)
        raise InputError(f"{name}: points {i} and {j} coincide ({p[i].tolist()})")
    # 4 points in general position = no three collinear among some 4; require the spread to be 2-D
    # and at least 4 points off every line through two others (enough for 8 independent equations)
    q = p - p.mean(axis=0)
    sv = np.linalg.svd(q, compute_uv=False)
    if sv[1] <= 1e-6 * sv[0]:
        raise InputError(f"{name}: all {n} points are collinear")
    if n == 4:
        for k in range(4):
            a, b, c = (p[i] for i in range(4) if i != k)
            area = abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
            if area <= 1e-6 * scale * scale:
                raise InputError(f"{name}: three of the 4 points are collinear (all but point {k})")


def dlt_homography(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """3×3 ``H`` with ``dst ~ H src`` from ≥ 4 correspondences, least squares by SVD (Eqn 4.2).

    Both point sets are Hartley-normalised first, which makes the SVD well conditioned; ``H`` is
    scaled so that ``H[2, 2] == 1``.
    """
    s = _as_points(src, "src")
    d = _as_points(dst, "dst")
    if len(s) != len(d):
        raise InputError(f"dlt: {len(s)} source points but {len(d)} destination points")
    check_configuration(s, "src")
    check_configuration(d, "dst")
    Ts, Td = normalising_transform(s), normalising_transform(d)
    sh = np.c_[s, np.ones(len(s))] @ Ts.T
    dh = np.c_[d, np.ones(len(d))] @ Td.T
    n = len(s)
    A = np.zeros((2 * n, 9))
    x, y = dh[:, 0:1], dh[:, 1:2]
    A[0::2, 3:6] = -sh
    A[0::2, 6:9] = y * sh
    A[1::2, 0:3] = sh
    A[1::2, 6:9] = -x * sh
    _, sv, vt = np.linalg.svd(A)
    if sv[-2] <= 1e-10 * sv[0]:
        raise InputError("dlt: the correspondences do not determine a unique homography")
    Hn = vt[-1].reshape(3, 3)
    H = np.linalg.inv(Td) @ Hn @ Ts
    if abs(H[2, 2]) < 1e-12:
        raise InputError("dlt: degenerate homography (maps a point to infinity)")
    return H / H[2, 2]


def dlt_homography_batch(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Many 4-point homographies at once: ``src`` (B, 4, 2) → ``dst`` (4, 2), shape (B, 3, 3).

    Used by the GA, which needs one DLT per individual per generation. Normalised DLT by a
    batched SVD; no degeneracy checks (the GA's displaced points stay near a valid start).
    """
    s = np.asarray(src, np.float64)
    d = np.asarray(dst, np.float64)
    B = s.shape[0]
    Td = normalising_transform(d)
    c = s.mean(axis=1, keepdims=True)
    md = np.sqrt(((s - c) ** 2).sum(-1)).mean(axis=1)
    sc = np.sqrt(2.0) / md
    Ts = np.zeros((B, 3, 3))
    Ts[:, 0, 0] = sc
    Ts[:, 1, 1] = sc
    Ts[:, 0, 2] = -sc * c[:, 0, 0]
    Ts[:, 1, 2] = -sc * c[:, 0, 1]
    Ts[:, 2, 2] = 1.0
    sh = np.concatenate([s, np.ones((B, 4, 1))], axis=2) @ np.transpose(Ts, (0, 2, 1))
    dh = np.c_[d, np.ones(4)] @ Td.T
    A = np.zeros((B, 8, 9))
    x, y = dh[None, :, 0:1], dh[None, :, 1:2]
    A[:, 0::2, 3:6] = -sh
    A[:, 0::2, 6:9] = y * sh
    A[:, 1::2, 0:3] = sh
    A[:, 1::2, 6:9] = -x * sh
    _, _, vt = np.linalg.svd(A)
    Hn = vt[:, -1].reshape(B, 3, 3)
    H = np.linalg.inv(Td)[None] @ Hn @ Ts
    return H / H[:, 2:3, 2:3]


def apply_homography(H: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Map (N, 2) points through ``H`` (with the perspective division)."""
    p = np.asarray(pts, np.float64).reshape(-1, 2)
    q = p @ H[:, :2].T + H[:, 2]
    return q[:, :2] / q[:, 2:3]


def corner_error_px(H_est: np.ndarray, H_true: np.ndarray, ref_corners: np.ndarray) -> np.ndarray:
    """Per-corner error in reference px: where ``H_est`` sends the true captured corner positions."""
    cap = apply_homography(np.linalg.inv(H_true), ref_corners)
    return np.linalg.norm(apply_homography(H_est, cap) - np.asarray(ref_corners, float), axis=1)
