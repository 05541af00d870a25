"""An angled pinhole camera over the sheet (thesis Fig 2.6): pose, homography and image formation.

World frame = the sheet: X right, Y down (mm, origin at the sheet centre), Z into the table.
The camera stands on the near (+Y) side, ``distance_mm`` from the centre, its optical axis
``tilt_deg`` from the sheet normal, so the far edge looks shorter (the thesis's measured H
shrinks it by ~0.85). Image = sheet reflectance warped by the exact homography, times a
lighting gradient and vignetting, blurred, with sensor noise, optionally radially distorted.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from robodraw_env.sim.config import CameraConfig


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@dataclass(frozen=True)
class CameraPose:
    """Intrinsics K and extrinsics (R world→camera, centre C in mm)."""

    K: np.ndarray
    R: np.ndarray
    C: np.ndarray
    size: tuple[int, int]  # (width, height) px

    def sheet_to_image(self) -> np.ndarray:
        """Homography: sheet mm (X, Y, world frame) → image px."""
        t = -self.R @ self.C
        H = self.K @ np.column_stack([self.R[:, 0], self.R[:, 1], t])
        return H / H[2, 2]

    def project(self, xy_mm: np.ndarray) -> np.ndarray:
        H = self.sheet_to_image()
        p = np.column_stack([np.asarray(xy_mm, float), np.ones(len(xy_mm))]) @ H.T
        return p[:, :2] / p[:, 2:3]


def make_pose(cfg: CameraConfig, sheet_size_mm: tuple[float, float], distance_mm: float,
              tilt_deg: float, yaw_deg: float, roll_deg: float,
              shift_frac: tuple[float, float] = (0.0, 0.0)) -> CameraPose:
    """Pose looking at the sheet centre; focal length chosen so the sheet spans ``cfg.fill``
    of the sensor (the lens is zoomed to frame the sheet, as the thesis's PTZ camera is)."""
    th = np.radians(tilt_deg)
    C = np.array([0.0, distance_mm * np.sin(th), -distance_mm * np.cos(th)])
    # base rotation: camera axes (x right, y down, z forward) in world; z looks at the centre
    R = _rot_x(-th)  # rows: camera axes expressed in world coords (world→camera)
    R = _rot_z(np.radians(roll_deg)) @ R @ _rot_z(np.radians(yaw_deg))
    C = _rot_z(-np.radians(yaw_deg)) @ C
    w, h = cfg.width_px, cfg.height_px
    sw, sh = sheet_size_mm
    corners = np.array([[-sw / 2, -sh / 2], [sw / 2, -sh / 2], [sw / 2, sh / 2], [-sw / 2, sh / 2]])
    unit = CameraPose(np.diag([1.0, 1.0, 1.0]), R, C, (w, h)).project(corners)
    ext = unit.max(axis=0) - unit.min(axis=0)
    f = min(cfg.fill * w / ext[0], cfg.fill * h / ext[1])
    mid = (unit.max(axis=0) + unit.min(axis=0)) / 2.0
    cx = w / 2.0 - f * mid[0] + shift_frac[0] * w
    cy = h / 2.0 - f * mid[1] + shift_frac[1] * h
    K = np.array([[f, 0, cx], [0, f, cy], [0, 0, 1.0]])
    return CameraPose(K, R, C, (w, h))


def lighting_gain(size: tuple[int, int], gradient: float, direction_rad: float,
                  vignetting: float) -> np.ndarray:
    """Multiplicative illumination (float32, (h, w)): a linear ramp and radial fall-off."""
    w, h = size
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    xn = (xx - w / 2) / (w / 2)
    yn = (yy - h / 2) / (h / 2)
    ramp = 0.5 * (np.cos(direction_rad) * xn + np.sin(direction_rad) * yn) / np.sqrt(2)
    r2 = (xn ** 2 + yn ** 2) / 2.0
    return ((1.0 + gradient * ramp) * (1.0 - vignetting * r2)).astype(np.float32)


_NORMAL_LUT = None


def gaussian_noise(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Standard-normal float32 noise by inverse-CDF lookup of 16-bit uniforms from ``rng``.

    Five times faster than ``rng.standard_normal`` for a camera frame; exact up to 2⁻¹⁶
    quantisation of the CDF (tails cut at ±4.3 σ), which sensor noise never resolves.
    """
    global _NORMAL_LUT
    if _NORMAL_LUT is None:
        from scipy.special import ndtri

        _NORMAL_LUT = ndtri((np.arange(65536) + 0.5) / 65536).astype(np.float32)
    return np.take(_NORMAL_LUT, rng.integers(0, 65536, shape, dtype=np.uint16))


def form_image(reflectance: np.ndarray, sheet_canvas_to_image: np.ndarray, cfg: CameraConfig,
               gain: np.ndarray, rng: np.random.Generator,
               maps: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The camera picture (uint8 grey, or RGB if ``cfg.color``) of a sheet reflectance map."""
    w, h = cfg.width_px, cfg.height_px
    bg = cfg.background / max(cfg.exposure, 1.0)
    img = cv2.warpPerspective(reflectance, sheet_canvas_to_image, (w, h), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=float(bg))
    img *= gain * cfg.exposure
    if cfg.blur_sigma_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), cfg.blur_sigma_px)
    if maps is not None:
        img = cv2.remap(img, maps[0], maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if cfg.noise_std > 0:
        img += gaussian_noise(rng, img.shape) * np.float32(cfg.noise_std)
    out = np.clip(img, 0, 255).astype(np.uint8)
    if cfg.color:
        # warm paper, near-black ink: a fixed white balance is enough for the vision tests
        out = np.stack([out, out, (out.astype(np.float32) * 0.93).astype(np.uint8)], axis=2)
    return out
