"""The camera's lens: intrinsics and distortion, ChArUco calibration, undistortion of captures.

A homography holds between the sheet and a *pinhole* picture; a real lens bends the sheet's
straight edges and moves the marks by pixels towards the image corners. Captures are therefore
undistorted (same camera matrix, so the pixel scale stays) before rectification. The lens is
calibrated once from pictures of a ChArUco board (OpenCV's ``CharucoDetector`` finds the
chessboard corners, identified by the markers between them, even on a partly visible board)
and stored in the hardware profile's ``camera`` section.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from robodraw_core.errors import InputError


@dataclass
class Lens:
    """OpenCV camera matrix ``K`` (3×3), distortion coefficients and the calibrated image size."""

    K: np.ndarray
    dist: np.ndarray
    size: tuple[int, int]  # (width, height) px the calibration holds for
    _maps: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.K = np.asarray(self.K, float).reshape(3, 3)
        self.dist = np.asarray(self.dist, float).ravel()
        if self.dist.size not in (4, 5, 8, 12, 14):
            raise InputError(f"lens: expected 4, 5, 8, 12 or 14 distortion coefficients, got {self.dist.size}")
        if not (self.K[0, 0] > 0 and self.K[1, 1] > 0):
            raise InputError(f"lens: focal lengths must be positive, got fx={self.K[0, 0]}, fy={self.K[1, 1]}")

    def undistort(self, image: np.ndarray) -> np.ndarray:
        """The pinhole picture (same size and camera matrix) of a capture through this lens."""
        a = np.asarray(image)
        h, w = a.shape[:2]
        if (w, h) != tuple(self.size):
            raise InputError(f"lens: calibrated for {self.size[0]}×{self.size[1]} px images, the "
                             f"capture is {w}×{h} px (recalibrate at this resolution)")
        if self._maps is None:
            self._maps = cv2.initUndistortRectifyMap(self.K, self.dist, None, self.K, (w, h), cv2.CV_32FC1)
        return cv2.remap(a, self._maps[0], self._maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def to_profile_fields(self) -> dict:
        """The hardware profile's ``camera`` fields holding this lens."""
        return {"camera_matrix": [round(float(v), 6) for v in self.K.ravel()],
                "dist_coeffs": [round(float(v), 8) for v in self.dist],
                "calibrated_size": [int(self.size[0]), int(self.size[1])]}


def lens_from_fields(camera_matrix: tuple[float, ...], dist_coeffs: tuple[float, ...],
                     calibrated_size: tuple[int, int]) -> Lens | None:
    """A ``Lens`` from the profile's fields; ``None`` when the camera is not calibrated."""
    if not camera_matrix:
        return None
    if len(camera_matrix) != 9:
        raise InputError(f"camera.camera_matrix: expected 9 numbers (row-major 3×3), got {len(camera_matrix)}")
    if not all(int(v) > 0 for v in calibrated_size):
        raise InputError(f"camera.calibrated_size: expected (width, height) > 0, got {list(calibrated_size)}")
    return Lens(np.array(camera_matrix, float), np.array(dist_coeffs or (0.0,) * 5, float),
                (int(calibrated_size[0]), int(calibrated_size[1])))


@dataclass(frozen=True)
class CharucoSpec:
    """The printed board: ``squares`` (x, y) chessboard squares, their and the markers' size."""

    squares: tuple[int, int] = (7, 5)
    square_mm: float = 30.0
    marker_mm: float = 22.0
    dictionary: str = "DICT_5X5_100"
    legacy: bool = False  # boards from OpenCV < 4.6 or calib.io with an even row count

    def board(self) -> cv2.aruco.CharucoBoard:
        from robodraw_env.vision.marks import aruco_dictionary

        sx, sy = self.squares
        if sx < 2 or sy < 2:
            raise InputError(f"--squares: expected at least 2x2 squares, got {sx}x{sy}")
        if not 0 < self.marker_mm < self.square_mm:
            raise InputError(f"--marker-mm ({self.marker_mm}) must be positive and smaller than "
                             f"--square-mm ({self.square_mm})")
        try:
            d = aruco_dictionary(self.dictionary)
        except ValueError:
            raise InputError(f"--dictionary: unknown ArUco dictionary {self.dictionary!r} "
                             f"(e.g. DICT_4X4_50, DICT_5X5_100, DICT_6X6_250)") from None
        if d.bytesList.shape[0] < (sx * sy) // 2:
            raise InputError(f"--dictionary {self.dictionary}: {d.bytesList.shape[0]} markers, a "
                             f"{sx}x{sy} board needs {(sx * sy) // 2}")
        b = cv2.aruco.CharucoBoard((sx, sy), float(self.square_mm), float(self.marker_mm), d)
        if self.legacy:
            b.setLegacyPattern(True)
        return b


@dataclass
class Calibration:
    lens: Lens
    rms_px: float  # reprojection RMS over all used corners
    frames_used: list[str]
    frames_rejected: dict[str, str]  # name -> why
    per_frame_rms_px: list[float]

    def to_dict(self) -> dict:
        d = self.lens.to_profile_fields()
        d.update(rms_px=round(self.rms_px, 4), frames_used=self.frames_used,
                 frames_rejected=self.frames_rejected,
                 per_frame_rms_px=[round(v, 4) for v in self.per_frame_rms_px])
        return d


def detect_charuco(image: np.ndarray, spec: CharucoSpec, board: cv2.aruco.CharucoBoard | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(object points (N, 3) mm, image points (N, 2) px) of the board's corners seen in ``image``."""
    from robodraw_env.vision.binarize import to_gray

    board = board or spec.board()
    gray = np.clip(to_gray(image), 0, 255).astype(np.uint8)
    det = cv2.aruco.CharucoDetector(board)
    corners, ids, _, _ = det.detectBoard(gray)
    if ids is None or len(ids) == 0:
        return np.zeros((0, 3)), np.zeros((0, 2))
    obj, img = board.matchImagePoints(corners, ids)
    return np.asarray(obj, float).reshape(-1, 3), np.asarray(img, float).reshape(-1, 2)


def calibrate_charuco(frames: list[tuple[str, np.ndarray]], spec: CharucoSpec, min_corners: int = 8,
                      model: str = "k1k2") -> Calibration:
    """Intrinsics and distortion from pictures of a ChArUco board (names for the report).

    ``model``: "k1k2" (radial k1, k2 and tangential p1, p2: the usual webcam model, stable from
    a dozen views) or "full" (OpenCV's 5 coefficients, k3 too). Frames with fewer than
    ``min_corners`` corners are skipped and listed; fewer than 3 usable frames is an error.
    """
    if model not in ("k1k2", "full"):
        raise InputError(f"model: expected 'k1k2' or 'full', got {model!r}")
    board = spec.board()
    objs, imgs, used, rejected = [], [], [], {}
    size: tuple[int, int] | None = None
    for name, image in frames:
        h, w = np.asarray(image).shape[:2]
        if size is None:
            size = (w, h)
        elif (w, h) != size:
            rejected[name] = f"{w}×{h} px, the first frame is {size[0]}×{size[1]} px"
            continue
        o, p = detect_charuco(image, spec, board)
        if len(o) < min_corners:
            rejected[name] = f"{len(o)} board corners found (< {min_corners})"
            continue
        objs.append(o.astype(np.float32))
        imgs.append(p.astype(np.float32))
        used.append(name)
    if len(objs) < 3:
        detail = "; ".join(f"{k}: {v}" for k, v in list(rejected.items())[:5])
        raise InputError(f"camera calibration: {len(objs)} usable board pictures, at least 3 are "
                         f"needed (check --squares, --dictionary, --legacy){': ' + detail if detail else ''}")
    assert size is not None
    flags = cv2.CALIB_FIX_K3 if model == "k1k2" else 0
    rms, K, dist, rvecs, tvecs = cv2.calibrateCamera(objs, imgs, size, None, None, flags=flags)
    per = []
    for o, p, rv, tv in zip(objs, imgs, rvecs, tvecs):
        q, _ = cv2.projectPoints(o, rv, tv, K, dist)
        per.append(float(np.sqrt(np.mean(np.sum((q.reshape(-1, 2) - p) ** 2, axis=1)))))
    return Calibration(Lens(K, np.asarray(dist).ravel()[:5], size), float(rms), used, rejected, per)


# --- the radial lens model the simulated camera applies (and undistortion inverts) --------
def lens_model(size: tuple[int, int], k1: float) -> tuple[np.ndarray, np.ndarray]:
    """The OpenCV camera matrix and distortion coefficients of the distortion ``distortion_maps``
    applies: radial about the image centre, in units of half the larger image side.

    ``cv2.undistort(image, *lens_model(size, k1))`` returns the pinhole picture, in which the
    executor's ``H_true`` holds (it describes the pinhole camera, not the lens).
    """
    w, h = size
    norm = max(w, h) / 2.0
    K = np.array([[norm, 0.0, w / 2.0], [0.0, norm, h / 2.0], [0.0, 0.0, 1.0]])
    return K, np.array([float(k1), 0.0, 0.0, 0.0, 0.0])


def distortion_maps(size: tuple[int, int], K: np.ndarray, k1: float) -> tuple[np.ndarray, np.ndarray]:
    """``cv2.remap`` maps that apply radial distortion x_d = x_u (1 + k1 r²) to a pinhole image
    (OpenCV's model with ``lens_model(size, k1)``; ``K``, the pinhole intrinsics, is not used:
    the lens's centre and scale are the image's)."""
    w, h = size
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    f, cx, cy = K[0, 0], K[0, 2], K[1, 2]
    norm = max(w, h) / 2.0
    xd, yd = (xx - w / 2) / norm, (yy - h / 2) / norm
    # invert x_d = x_u (1 + k1 |x_u|²) by fixed-point iteration (small k1)
    xu, yu = xd.copy(), yd.copy()
    for _ in range(8):
        s = 1.0 + k1 * (xu ** 2 + yu ** 2)
        xu, yu = xd / s, yd / s
    del f, cx, cy
    return ((xu * norm + w / 2).astype(np.float32), (yu * norm + h / 2).astype(np.float32))
