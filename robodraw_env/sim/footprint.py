"""The brush footprint: an ellipse whose size follows depth and whose shape follows the brush.

Width across the stroke grows with depth (Fig 4.14, ``BrushParams.width_mm``); the bent tuft
stretches along the drag direction (tip → holder) in proportion to the lag; a 5-DOF robot's
z-rotation turns a non-round tuft (``tuft_aspect``) and pitch leans the brush so its contact
patch stretches by 1/cos(pitch) along the rotation heading. Each footprint is a 2×2 shape
matrix S (mm²): the ellipse {d : dᵀ S⁻¹ d ≤ 1}.
"""

from __future__ import annotations

import numpy as np

from robodraw_env.sim.brush import BrushParams


def _stretch(S: np.ndarray, u: np.ndarray, s: np.ndarray) -> np.ndarray:
    """S' = A S Aᵀ with A = I + (s − 1) u uᵀ (stretch by ``s`` along unit vectors ``u``)."""
    A = np.eye(2)[None] + (s - 1.0)[:, None, None] * (u[:, :, None] * u[:, None, :])
    return A @ S @ np.transpose(A, (0, 2, 1))


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return np.where(n > 1e-9, v / np.maximum(n, 1e-12), fallback)


def footprint_shapes(params: BrushParams, depth_mm: np.ndarray, lag_mm: np.ndarray,
                     rotation_deg: np.ndarray | None = None,
                     pitch_deg: np.ndarray | None = None) -> np.ndarray:
    """Shape matrices (N, 2, 2) in mm² of the footprints at ``depth_mm`` (N,) with tip lag
    ``lag_mm`` (N, 2) = holder − tip. Zero where the tip is off the paper."""
    n = len(depth_mm)
    w = params.width_mm(depth_mm)
    S = (w / 2.0)[:, None, None] ** 2 * np.eye(2)[None]
    rot = np.zeros(n) if rotation_deg is None else np.radians(rotation_deg)
    heading = np.stack([np.cos(rot), np.sin(rot)], axis=1)
    s_rot = np.full(n, params.tuft_aspect)
    if pitch_deg is not None:
        s_rot = s_rot / np.maximum(np.cos(np.radians(np.clip(pitch_deg, -80, 80))), 0.17)
    if np.any(s_rot != 1.0):
        S = _stretch(S, heading, s_rot)
    lag_len = np.linalg.norm(lag_mm, axis=1)
    if params.drag_elongation > 0:
        u = _unit(lag_mm, heading)
        s_drag = 1.0 + params.drag_elongation * lag_len / np.maximum(w, 0.05)
        S = _stretch(S, u, s_drag)
    return S


def swept_halfwidth(S: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Half-width (N,) of the band an ellipse sweeps moving along unit ``direction`` (N, 2):
    its support along the normal, sqrt(nᵀ S n)."""
    nrm = np.stack([-direction[:, 1], direction[:, 0]], axis=1)
    q = np.einsum("ni,nij,nj->n", nrm, S, nrm)
    return np.sqrt(np.maximum(q, 0.0))


def ellipse_axes(S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Semi-major, semi-minor (mm) and major-axis angle (deg, from x, y down) of each S."""
    vals, vecs = np.linalg.eigh(S)
    a = np.sqrt(np.maximum(vals[:, 1], 0.0))
    b = np.sqrt(np.maximum(vals[:, 0], 0.0))
    ang = np.degrees(np.arctan2(vecs[:, 1, 1], vecs[:, 0, 1]))
    return a, b, ang
