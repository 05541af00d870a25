"""Chapter 7 footprint characterisation: the tuft filmed from below a glass plate.

The rig (thesis §2.4, Fig 2.7–2.8): the brush moves on a transparent plate over a blue liquid;
a camera below films the yellow tuft at 20–30 frames/s. Each frame is segmented and the
footprint region measured — area, centroid, major/minor axis length of the same-second-moment
ellipse, eccentricity, orientation (Fig 7.4–7.7) — and the union of all footprints is the
would-be stroke (Fig 7.3). ``render_video`` produces such a video from the sim's brush (frames
shown as a top view, x right, y down), so the analysis and the model fit can be tested.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from robodraw_core.errors import InputError
from robodraw_env.sim.brush import BrushParams, simulate_fast
from robodraw_env.sim.footprint import ellipse_axes, footprint_shapes

BLUE_BGR = (150, 70, 20)
YELLOW_BGR = (40, 205, 235)
IMAGE_EXTS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


@dataclass(frozen=True)
class Trajectory:
    """Commanded brush motion sampled uniformly in time: holder (x, y) mm and z mm."""

    t_s: np.ndarray
    xy_mm: np.ndarray
    z_mm: np.ndarray

    @property
    def dt(self) -> float:
        return float(self.t_s[1] - self.t_s[0])


def spiral_trajectory(duration_s: float = 4.0, dt: float = 0.005, turns: float = 2.0,
                      radius_mm: float = 12.0, depth_mm: float = 2.0) -> Trajectory:
    """Thesis Result 1: a spiral with pen pressure 0 → −2 units (1 unit = 1 mm) and back.
    Sampled every 5 ms, like the tablet input."""
    t = np.arange(0.0, duration_s + 1e-9, dt)
    u = t / duration_s
    r = radius_mm * (0.25 + 0.75 * u)
    a = 2 * np.pi * turns * u
    xy = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    z = -depth_mm * np.sin(np.pi * u) ** 0.7
    return Trajectory(t, xy, z)


def spring_trajectory(duration_s: float = 4.0, dt: float = 0.005, loops: int = 5,
                      length_mm: float = 36.0, loop_mm: float = 5.0,
                      depth_mm: float = 1.6) -> Trajectory:
    """Thesis Result 2: a "spring" — loops drawn along a line — with varying pressure."""
    t = np.arange(0.0, duration_s + 1e-9, dt)
    u = t / duration_s
    a = 2 * np.pi * loops * u
    xy = np.stack([-length_mm / 2 + length_mm * u + loop_mm * np.cos(a), loop_mm * np.sin(a)],
                  axis=1)
    z = -depth_mm * (0.55 + 0.45 * np.sin(2 * np.pi * u * 1.5)) * np.minimum(1.0, 8 * u)
    return Trajectory(t, xy, z)


def simulate_trajectory(traj: Trajectory, params: BrushParams, touch_mm: float = 0.05
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tip path (N, 2), depth (N,) and footprint shapes (N, 2, 2) on the flat glass."""
    depth = -traj.z_mm + touch_mm
    tip = simulate_fast([traj.xy_mm], [depth], params, traj.dt, settle_steps=0)[0]
    S = footprint_shapes(params, depth, traj.xy_mm - tip)
    return tip, depth, S


@dataclass(frozen=True)
class VideoSettings:
    """The under-glass camera: frame size, scale (px per mm) and frame rate."""

    width_px: int = 320
    height_px: int = 240
    px_per_mm: float = 7.0
    fps: float = 25.0
    noise_std: float = 3.0
    blur_sigma_px: float = 0.8


def render_video(traj: Trajectory, params: BrushParams, rng: np.random.Generator,
                 video: VideoSettings | None = None, touch_mm: float = 0.05
                 ) -> tuple[list[np.ndarray], dict[str, Any]]:
    """BGR frames of the footprint seen from below, and the ground truth per frame."""
    v = video or VideoSettings()
    tip, depth, S = simulate_trajectory(traj, params, touch_mm)
    frame_t = np.arange(0.0, traj.t_s[-1] + 1e-9, 1.0 / v.fps)
    idx = np.minimum(np.searchsorted(traj.t_s, frame_t), len(traj.t_s) - 1)
    a, b, ang = ellipse_axes(S[idx])
    centre = np.array([v.width_px / 2.0, v.height_px / 2.0])
    frames = []
    for k, i in enumerate(idx):
        img = np.empty((v.height_px, v.width_px, 3), np.uint8)
        img[:] = BLUE_BGR
        if depth[i] > 0 and a[k] > 0:
            c = tip[i] * v.px_per_mm + centre
            cv2.ellipse(img, (int(round(c[0] * 16)), int(round(c[1] * 16))),
                        # cv2 also fills the rim pixels: shrink by half a pixel
                        (max(1, int(round((a[k] * v.px_per_mm - 0.5) * 16))),
                         max(1, int(round((b[k] * v.px_per_mm - 0.5) * 16)))),
                        float(ang[k]), 0, 360, YELLOW_BGR, -1, cv2.LINE_AA, 4)
        f = img.astype(np.float32)
        if v.blur_sigma_px > 0:
            f = cv2.GaussianBlur(f, (0, 0), v.blur_sigma_px)
        f += rng.normal(0.0, v.noise_std, f.shape).astype(np.float32)
        frames.append(np.clip(f, 0, 255).astype(np.uint8))
    truth = {"t_s": frame_t, "tip_px": tip[idx] * v.px_per_mm + centre,
             "holder_px": traj.xy_mm[idx] * v.px_per_mm + centre, "depth_mm": depth[idx],
             "semi_axes_px": np.stack([a, b], axis=1) * v.px_per_mm}
    return frames, truth


# --- reading / writing -----------------------------------------------------------------------
def write_frames(frames: list[np.ndarray], path: str | Path, fps: float = 25.0) -> Path:
    """A frame folder (``frame_00000.png`` …) or, for ``.avi``, an MJPG video."""
    p = Path(path)
    if p.suffix.lower() == ".avi":
        p.parent.mkdir(parents=True, exist_ok=True)
        h, w = frames[0].shape[:2]
        wr = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
        if not wr.isOpened():
            raise InputError(f"{p}: cannot open a video writer (MJPG)")
        for f in frames:
            wr.write(f)
        wr.release()
        return p
    p.mkdir(parents=True, exist_ok=True)
    for i, f in enumerate(frames):
        cv2.imwrite(str(p / f"frame_{i:05d}.png"), f)
    return p


def read_frames(path: str | Path) -> list[np.ndarray]:
    """BGR frames from a video file or a folder of images (sorted by name)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.suffix.lower() in IMAGE_EXTS)
        if not files:
            raise InputError(f"{p}: no image frames ({', '.join(IMAGE_EXTS)}) in this folder")
        frames = []
        for f in files:
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            if img is None:
                raise InputError(f"{f}: not a readable image")
            frames.append(img)
        return frames
    if not p.exists():
        raise InputError(f"{p}: video file or frame folder not found")
    cap = cv2.VideoCapture(str(p))
    frames = []
    while cap.isOpened():
        ok, img = cap.read()
        if not ok:
            break
        frames.append(img)
    cap.release()
    if not frames:
        raise InputError(f"{p}: no frames could be decoded (not a video OpenCV can read?)")
    return frames


# --- analysis ----------------------------------------------------------------------------------
def segment_footprint(frame: np.ndarray) -> np.ndarray:
    """The tuft's footprint (bool): yellow against the blue background, largest region only."""
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise InputError(f"footprint frame: expected a colour (H, W, 3) image, got {frame.shape}")
    hsv = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    m = ((h >= 10) & (h <= 45) & (s >= 60) & (v >= 70)).astype(np.uint8)
    m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    if n <= 1:
        return np.zeros(m.shape, bool)
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return lab == k


def region_properties(mask: np.ndarray) -> dict[str, float]:
    """Area (px), centroid (x, y px), major/minor axis length (px) of the same-second-moment
    ellipse, eccentricity e = sqrt(1 − b²/a²) and orientation (deg from the x axis, −90…90,
    counter-clockwise as seen on screen) — the properties of thesis §7.2."""
    ys, xs = np.nonzero(mask)
    area = float(len(xs))
    if area == 0:
        nan = float("nan")
        return {"area": 0.0, "cx": nan, "cy": nan, "major": 0.0, "minor": 0.0,
                "eccentricity": nan, "orientation_deg": nan}
    cx, cy = xs.mean(), ys.mean()
    dx, dy = xs - cx, ys - cy
    # second moments with the 1/12 pixel-extent term (as MATLAB/skimage regionprops)
    uxx = float(np.mean(dx * dx)) + 1.0 / 12.0
    uyy = float(np.mean(dy * dy)) + 1.0 / 12.0
    uxy = float(np.mean(dx * dy))
    common = np.sqrt((uxx - uyy) ** 2 + 4 * uxy ** 2)
    major = 2 * np.sqrt(2) * np.sqrt(uxx + uyy + common)
    minor = 2 * np.sqrt(2) * np.sqrt(max(uxx + uyy - common, 0.0))
    ecc = float(np.sqrt(max(1.0 - (minor / major) ** 2, 0.0))) if major > 0 else 0.0
    ang = 0.5 * np.degrees(np.arctan2(-2 * uxy, uxx - uyy))  # y down → screen CCW positive
    return {"area": area, "cx": float(cx), "cy": float(cy), "major": float(major),
            "minor": float(minor), "eccentricity": ecc, "orientation_deg": float(ang)}


@dataclass
class FootprintReport:
    """Per-frame footprint properties and the union of all footprints (the would-be stroke)."""

    frames: list[dict[str, float]]
    union: np.ndarray
    fps: float
    px_per_mm: float | None = None
    extras: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        keys = ("area", "cx", "cy", "major", "minor", "eccentricity", "orientation_deg")
        per = {k: [None if not np.isfinite(f[k]) else round(f[k], 3) for f in self.frames]
               for k in keys}
        touching = [f for f in self.frames if f["area"] > 0]
        d: dict[str, Any] = {"n_frames": len(self.frames), "fps": self.fps,
                             "frames_touching": len(touching), **per,
                             "union_area": int(self.union.sum())}
        if self.px_per_mm:
            d["px_per_mm"] = self.px_per_mm
            d["union_area_mm2"] = round(float(self.union.sum()) / self.px_per_mm ** 2, 3)
        d.update(self.extras)
        return d


def characterize(frames: list[np.ndarray], fps: float = 25.0,
                 px_per_mm: float | None = None) -> FootprintReport:
    """Segment and measure every frame; union the footprints."""
    if not frames:
        raise InputError("footprint: no frames")
    union = np.zeros(frames[0].shape[:2], bool)
    props = []
    for i, f in enumerate(frames):
        if f.shape[:2] != union.shape:
            raise InputError(f"footprint: frame {i} is {f.shape[:2]}, frame 0 is {union.shape}")
        m = segment_footprint(f)
        union |= m
        props.append(region_properties(m))
    return FootprintReport(props, union, fps, px_per_mm)


def plot_report(report: FootprintReport, path: str | Path) -> None:
    """Fig 7.3/7.5 (union + centroids) and Fig 7.4, 7.6, 7.7 (area, axes, orientation)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = report.to_dict()
    n = np.arange(len(report.frames))
    fig, ax = plt.subplots(2, 3, figsize=(12, 6.5))
    ax[0, 0].imshow(report.union, cmap="gray_r")
    ax[0, 0].plot(d["cx"], d["cy"], ".", ms=3, color="C3")
    ax[0, 0].set_title("would-be stroke + centroids (Fig 7.3, 7.5)")
    ax[0, 1].plot(n, d["area"])
    ax[0, 1].set_title("area (px, Fig 7.4)")
    ax[0, 2].plot(n, d["major"], label="major")
    ax[0, 2].plot(n, d["minor"], label="minor")
    ax[0, 2].legend()
    ax[0, 2].set_title("axis lengths (px, Fig 7.6)")
    ax[1, 0].plot(n, [np.nan if v is None else v for v in d["orientation_deg"]])
    ax[1, 0].set_title("orientation (deg, Fig 7.7)")
    ax[1, 1].plot(n, [np.nan if v is None else v for v in d["eccentricity"]])
    ax[1, 1].set_title("eccentricity")
    ax[1, 2].axis("off")
    for a in ax.ravel()[1:5]:
        a.set_xlabel("frame")
    fig.tight_layout()
    fig.savefig(str(path), dpi=100)
    plt.close(fig)
