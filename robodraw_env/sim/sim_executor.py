"""The simulated executor: plan → brush dynamics on uneven paper → ink → an angled photo.

Implements :class:`robodraw_env.executor.Executor`. ``reset`` draws one episode's brush, board
unevenness, camera pose and lighting; every ``execute`` is a fresh sheet (new sheet waviness,
texture and sensor noise from its ``rng``) on the same board, brush and camera.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import cv2
import numpy as np

from planners.types import DrawingPlan
from robodraw_core.errors import InputError
from robodraw_env.executor import Execution
from robodraw_env.sim import library
from robodraw_env.sim.brush import BrushParams, simulate_fast, simulate_pymunk
from robodraw_env.sim.camera import (
    CameraPose,
    form_image,
    lighting_gain,
    make_pose,
)
from robodraw_env.sim.canvas import CanvasGeometry, deposit, downsample
from robodraw_env.sim.config import BrushConfig, SimConfig
from robodraw_env.sim.footprint import footprint_shapes, swept_halfwidth
from robodraw_env.sim.motion import time_parametrize
from robodraw_env.sim.paper import HeightField, smooth_field
from robodraw_env.sim.tuft import TuftResult, contact_points, disc_shapes, simulate_tuft
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.lens import distortion_maps
from robodraw_env.vision.marks import render_marks

DISTANCE_MM = 550.0  # camera to sheet centre (sets the perspective strength, see camera.py)


@dataclass(frozen=True)
class EpisodeParams:
    """What ``reset`` draws: everything that stays fixed through one episode."""

    brush: BrushParams
    paper_height_std_mm: float
    board_seed: int
    texture_seed: int
    tilt_deg: float
    yaw_deg: float
    roll_deg: float
    shift_frac: tuple[float, float]
    light_gradient: float
    light_direction_rad: float
    sheet_std_mm: float | None = None  # None: the config's
    brush_name: str = "default"
    paper_name: str = "default"

    def as_dict(self) -> dict[str, Any]:
        return {"brush": self.brush.as_dict(), "brush_name": self.brush_name,
                "paper_name": self.paper_name, "paper_height_std_mm": self.paper_height_std_mm,
                "camera_tilt_deg": self.tilt_deg, "camera_yaw_deg": self.yaw_deg,
                "camera_roll_deg": self.roll_deg, "camera_shift_frac": list(self.shift_frac),
                "light_gradient": self.light_gradient,
                "light_direction_rad": self.light_direction_rad}


def _logu(rng: np.random.Generator, value: float, rel: float) -> float:
    return float(value * np.exp(rng.uniform(-rel, rel))) if rel > 0 else float(value)


class SimExecutor:
    """A simulated brush-drawing robot with a camera (implements ``Executor``)."""
    calibration_rectification = "oracle"  # the sim knows its true homography (Executor)

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.episode: EpisodeParams | None = None
        self._cache: dict[Any, Any] = {}

    # --- episode ---------------------------------------------------------------------------
    def reset(self, rng: np.random.Generator) -> None:
        """Draw the episode's brush, board unevenness, camera pose and lighting from ``rng``."""
        cfg, rz = self.config, self.config.randomize
        cam = cfg.camera
        if rz.enabled:
            spec, pspec = library.sample(rng, rz.library)
            bcfg = spec.apply(cfg.brush) if spec is not None else cfg.brush
            pcfg = pspec.apply_paper(cfg.paper) if pspec is not None else cfg.paper
            b = BrushParams.from_config(bcfg)
            if pspec is not None:
                b = replace(b, friction_coeff=b.friction_coeff * pspec.friction_x,
                            bleed_mm=pspec.bleed_mm)
            b = replace(
                b,
                lean_dir_rad=float(rng.uniform(-np.pi, np.pi)),
                lean_mm_per_mm=_logu(rng, b.lean_mm_per_mm, rz.lean_rel),
                preload_N=_logu(rng, b.preload_N, rz.friction_rel),
                stiffness_N_m=_logu(rng, b.stiffness_N_m, rz.stiffness_rel),
                damping_Ns_m=_logu(rng, b.damping_Ns_m, rz.damping_rel),
                drag_Ns_m_per_mm=_logu(rng, b.drag_Ns_m_per_mm, rz.damping_rel),
                friction_coeff=_logu(rng, b.friction_coeff, rz.friction_rel),
                width_per_mm=_logu(rng, b.width_per_mm, rz.width_rel),
                ink_density=float(np.clip(_logu(rng, b.ink_density, rz.ink_rel), 0.0, 1.0)),
                feed_mm_s=_logu(rng, b.feed_mm_s, rz.feed_rel),
            )
            u = lambda s: float(rng.uniform(-s, s))  # noqa: E731
            ep = EpisodeParams(
                brush=b,
                paper_height_std_mm=_logu(rng, pcfg.height_std_mm, rz.paper_height_rel),
                board_seed=int(rng.integers(2**63)), texture_seed=int(rng.integers(2**63)),
                tilt_deg=float(np.clip(cam.tilt_deg + u(rz.camera_tilt_deg), 0.0, 75.0)),
                yaw_deg=cam.yaw_deg + u(rz.camera_yaw_deg),
                roll_deg=cam.roll_deg + u(rz.camera_roll_deg),
                shift_frac=(u(rz.camera_shift_frac), u(rz.camera_shift_frac)),
                light_gradient=float(np.clip(_logu(rng, max(cam.light_gradient, 1e-6),
                                                   rz.light_rel), 0.0, 0.9)),
                light_direction_rad=float(rng.uniform(0, 2 * np.pi)),
                sheet_std_mm=pcfg.sheet_std_mm,
                brush_name=spec.name if spec is not None else "default",
                paper_name=pspec.name if pspec is not None else "default",
            )
        else:
            b = BrushParams.from_config(cfg.brush)
            ep = EpisodeParams(b, cfg.paper.height_std_mm, int(rng.integers(2**63)),
                               int(rng.integers(2**63)), cam.tilt_deg, cam.yaw_deg, cam.roll_deg,
                               (0.0, 0.0), cam.light_gradient, float(rng.uniform(0, 2 * np.pi)))
        self.episode = ep
        self._cache.clear()

    def close(self) -> None:
        self._cache.clear()

    # --- geometry helpers ------------------------------------------------------------------
    def layout_for(self, plan: DrawingPlan) -> SheetLayout:
        marks = self.config.paper.marks
        h, w = plan.image_shape
        return SheetLayout(image_size=(w, h), px_per_mm=plan.px_per_mm,
                           margin_mm=self.config.paper.margin_mm,
                           use_crosses=marks in ("both", "crosses"),
                           use_aruco=marks in ("both", "aruco"))

    def _paper(self, layout: SheetLayout, rng: np.random.Generator) -> HeightField:
        """Board (per episode, cached) + this sheet's waviness (fresh), over the sheet in mm."""
        assert self.episode is not None
        pc = self.config.paper
        x0, y0, x1, y1 = (v / layout.px_per_mm for v in layout.sheet_bounds_px())
        size, origin = (x1 - x0, y1 - y0), (x0, y0)
        key = ("board", size, origin)
        if key not in self._cache:
            std = self.episode.paper_height_std_mm
            sstd = (pc.sheet_std_mm if self.episode.sheet_std_mm is None
                    else self.episode.sheet_std_mm)
            board_std = float(np.sqrt(max(std ** 2 - sstd ** 2, 0.0)))
            self._cache[key] = smooth_field(np.random.default_rng(self.episode.board_seed), size,
                                            origin, pc.grid_mm, pc.correlation_mm, board_std,
                                            pc.tilt_mm_per_100mm)
        board: HeightField = self._cache[key]
        sheet_std = (pc.sheet_std_mm if self.episode.sheet_std_mm is None
                     else self.episode.sheet_std_mm)
        if sheet_std <= 0:
            return board
        sheet = smooth_field(rng, size, origin, pc.grid_mm, pc.correlation_mm, sheet_std)
        return board + sheet

    # --- execution -------------------------------------------------------------------------
    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        """Draw ``plan`` on a fresh sheet and photograph it (see the module docstring)."""
        t0 = time.perf_counter()
        if self.episode is None:
            self.reset(rng)
        assert self.episode is not None
        if plan.px_per_mm <= 0 or min(plan.image_shape) <= 0:
            raise InputError(f"plan: bad image_shape {plan.image_shape} / px_per_mm "
                             f"{plan.px_per_mm}")
        cfg = self.config
        ppm = plan.px_per_mm
        bp = feed_for_scale(self.episode.brush, cfg.brush, ppm)
        layout = self.layout_for(plan)
        paper = self._paper(layout, rng)

        # holder paths in mm at the integration spacing; depth below the local paper surface
        dt = cfg.brush.step_mm / bp.feed_mm_s
        settle = max(1, int(round(cfg.brush.dwell_s / dt)))
        holders, zs, rots, pitches = _holder_paths(plan, bp, dt)
        depths = _depths(holders, zs, paper, cfg.brush.touch_mm, cfg.brush.approach_mm,
                         cfg.brush.descent_mm)
        tips, tuft, ink_params = self._dynamics(holders, depths, dt, settle, bp)
        t_dyn = time.perf_counter()

        ink = self._ink(plan, holders, depths, tips, tuft, rots, pitches, ink_params)
        t_ink = time.perf_counter()

        captured, H_true, cam_info = self._capture(plan, layout, ink, rng)
        t_end = time.perf_counter()
        info = {
            "tip_paths_px": [t * ppm for t in tips],
            "holder_paths_px": [hd * ppm for hd in holders],
            "end_offset_px": [float(np.linalg.norm(hd[-1] - t[-1]) * ppm)
                              for hd, t in zip(holders, tips)],
            "dt_s": dt,
            "params": self.episode.as_dict(),
            "camera": cam_info,
            "seconds": {"dynamics": t_dyn - t0, "ink": t_ink - t_dyn, "camera": t_end - t_ink,
                        "total": t_end - t0},
        }
        return Execution(captured=captured, layout=layout, H_true=H_true, ink=ink, info=info)

    def _dynamics(self, holders: list[np.ndarray], depths: list[np.ndarray], dt: float,
                  settle: int, bp: BrushParams
                  ) -> tuple[list[np.ndarray], TuftResult | None, BrushParams]:
        """Contact paths of every stroke from the configured engine: the tips, the tuft's
        chain (``tuft`` engine only) and the brush parameters the ink is laid with."""
        engine = self.config.brush.engine
        lean = None
        if bp.lean_mm_per_mm > 0 and engine != "pymunk":
            # pressed down, the hairs splay towards their natural curve: the contact
            # rests off the ferrule axis, more so the deeper the brush goes
            u = np.array([np.cos(bp.lean_dir_rad), np.sin(bp.lean_dir_rad)])
            lean = [bp.lean_mm_per_mm * np.maximum(d, 0.0)[:, None] * u for d in depths]
        if engine == "tuft":
            tuft = simulate_tuft(holders, depths, bp, dt, settle, lean)
            return tuft.tips, tuft, bp
        if engine == "pymunk":
            return (simulate_pymunk(holders, depths, bp, dt, settle,
                                    self.config.brush.pymunk_dt_s), None, bp)
        ink_params = replace(bp, friction_coeff=bp.friction_coeff * bp.surrogate_friction_x,
                             drag_elongation=bp.surrogate_elongation)
        rest = holders if lean is None else [h + v for h, v in zip(holders, lean)]
        return simulate_fast(rest, depths, ink_params, dt, settle), None, ink_params

    def _ink(self, plan: DrawingPlan, holders: list[np.ndarray], depths: list[np.ndarray],
             tips: list[np.ndarray], tuft: TuftResult | None, rots: list[np.ndarray | None],
             pitches: list[np.ndarray | None], ink_params: BrushParams) -> np.ndarray:
        """Ink coverage in [0, 1] over the image (ink beyond it is clipped), laid on a
        supersampled canvas and brought down to the image's pixels."""
        assert self.episode is not None
        cfg = self.config
        ppm = plan.px_per_mm
        cppm = cfg.canvas_px_per_mm or ppm
        ss = cfg.supersample
        h, w = plan.image_shape
        hh, ww = max(1, int(round(h * cppm / ppm))), max(1, int(round(w * cppm / ppm)))
        geom = CanvasGeometry((hh * ss, ww * ss), (0.0, 0.0), cppm / ppm * ss)
        canvas = np.zeros(geom.shape, np.float32)
        if tips and tuft is not None:
            self._deposit_tuft(canvas, geom, ppm, holders, depths, tuft, rots, pitches)
        elif tips:
            self._deposit_all(canvas, geom, ppm, holders, depths, tips, rots, pitches, ink_params)
        ink = downsample(canvas, ss)
        if ink.shape != (h, w):
            ink = np.clip(cv2.resize(ink, (w, h), interpolation=cv2.INTER_LINEAR), 0.0, 1.0)
        ink *= np.float32(self.episode.brush.ink_density)
        return ink

    def _capture(self, plan: DrawingPlan, layout: SheetLayout, ink: np.ndarray,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
        """The camera's picture, its exact H and intrinsics; without a camera, the ink itself
        as a grey image in the reference frame (H the identity)."""
        if self.config.render_camera:
            captured, H_true, pose = self._photograph(plan, layout, ink, rng)
            return captured, H_true, {"K": pose.K.tolist(), "size": list(pose.size)}
        return np.round(255.0 * (1.0 - ink)).astype(np.uint8), np.eye(3), {}

    def _deposit_all(self, canvas: np.ndarray, geom: CanvasGeometry, ppm: float,
                     holders: list[np.ndarray], depths: list[np.ndarray],
                     tips: list[np.ndarray], rots: list[np.ndarray | None],
                     pitches: list[np.ndarray | None], bp: BrushParams) -> None:
        """Footprints of every stroke, laid end to end and computed in one vectorised pass."""
        lens = np.array([len(t) for t in tips])
        breaks = np.zeros(int(lens.sum()), bool)
        breaks[np.concatenate([[0], np.cumsum(lens)[:-1]])] = True
        extra = [len(t) - len(hd) for t, hd in zip(tips, holders)]
        tip = np.vstack(tips)
        hold_all = np.vstack([np.vstack([hd, np.repeat(hd[-1:], x, axis=0)])
                              for hd, x in zip(holders, extra)])
        dep_all = np.concatenate([_extend(d, x) for d, x in zip(depths, extra)])
        rot_all = _concat_optional(rots, extra, lens)
        pitch_all = _concat_optional(pitches, extra, lens)
        lag = hold_all - tip
        S = footprint_shapes(bp, dep_all, lag, rot_all, pitch_all)
        move = _diff_within(tip, breaks)
        hold_move = _diff_within(hold_all, breaks)
        dirn = _unit_or(move, hold_move, lag)
        hw = np.where(dep_all > 0, swept_halfwidth(S, dirn), 0.0)
        deposit(canvas, geom, tip * ppm, hw * ppm, dirn, S * ppm ** 2, breaks)

    def _deposit_tuft(self, canvas: np.ndarray, geom: CanvasGeometry, ppm: float,
                      holders: list[np.ndarray], depths: list[np.ndarray], tuft: TuftResult,
                      rots: list[np.ndarray | None], pitches: list[np.ndarray | None]) -> None:
        """Ink of the tuft: every contact point along the touching part of the chain swept as
        its own path (the footprint's length along the drag is the chain's spread)."""
        assert self.episode is not None
        bp = self.episode.brush
        extra = [len(n) - len(hd) for n, hd in zip(tuft.nodes, holders)]
        dep = [_extend(d, x) for d, x in zip(depths, extra)]
        # enough contact points that neighbours' discs overlap along the longest contact
        xs, rs = [], []
        for nodes, d in zip(tuft.nodes, dep):
            span = np.linalg.norm(nodes[:, 0] - nodes[:, -1], axis=1).max(initial=0.0)
            k = int(np.clip(np.ceil(span / max(0.5 * bp.width_tip_mm, 0.1)) + 2, 3, 16))
            xy, r = contact_points(bp, nodes, d, k)
            xs.append(xy)
            rs.append(r)
        paths, radii, lens = [], [], []
        for xy, r in zip(xs, rs):
            for c in range(xy.shape[1]):
                paths.append(xy[:, c])
                radii.append(r[:, c])
                lens.append(len(xy))
        lens_a = np.array(lens)
        breaks = np.zeros(int(lens_a.sum()), bool)
        breaks[np.concatenate([[0], np.cumsum(lens_a)[:-1]])] = True
        P = np.vstack(paths)
        R = np.concatenate(radii)
        # 5 DOF: a flat tuft turned by the rotation, leaned contact stretched by the pitch
        def per_path(values: list) -> list:  # a stroke's value for each of its contact paths
            return [v for v, xy in zip(values, xs) for _ in range(xy.shape[1])]

        rot_all = _concat_optional(per_path(rots), per_path(extra), lens_a)
        pitch_all = _concat_optional(per_path(pitches), per_path(extra), lens_a)
        S = disc_shapes(bp, R, rot_all, pitch_all)
        move = _diff_within(P, breaks)
        dirn = _unit_or(move, np.tile([1.0, 0.0], (len(P), 1)))
        hw = np.where(R > 0, swept_halfwidth(S, dirn), 0.0)
        deposit(canvas, geom, P * ppm, hw * ppm, dirn, S * ppm ** 2, breaks)

    # --- camera ----------------------------------------------------------------------------
    def camera_pose(self, layout: SheetLayout) -> CameraPose:
        assert self.episode is not None
        ep = self.episode
        x0, y0, x1, y1 = layout.sheet_bounds_px()
        size_mm = ((x1 - x0) / layout.px_per_mm, (y1 - y0) / layout.px_per_mm)
        return make_pose(self.config.camera, size_mm, DISTANCE_MM, ep.tilt_deg, ep.yaw_deg,
                         ep.roll_deg, ep.shift_frac)

    def reference_to_image(self, layout: SheetLayout) -> np.ndarray:
        """Exact homography reference px → captured px (the inverse of ``H_true``)."""
        w, h = layout.image_size
        s = 1.0 / layout.px_per_mm
        A = np.array([[s, 0, -w / 2 * s], [0, s, -h / 2 * s], [0, 0, 1.0]])
        M = self.camera_pose(layout).sheet_to_image() @ A
        return M / M[2, 2]

    def _photograph(self, plan: DrawingPlan, layout: SheetLayout, ink: np.ndarray,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, CameraPose]:
        assert self.episode is not None
        cfg, ep = self.config, self.episode
        x0, y0, x1, y1 = layout.sheet_bounds_px()
        m = int(np.ceil(-x0))
        h, w = plan.image_shape
        sh, sw = h + 2 * m, w + 2 * m
        key = ("sheet", layout, sh, sw)
        if key not in self._cache:
            T = np.array([[1.0, 0, m], [0, 1.0, m], [0, 0, 1]])
            marks = render_marks(layout, (sh, sw), T)
            trng = np.random.default_rng(ep.texture_seed)
            tex = cv2.GaussianBlur(trng.standard_normal((sh, sw), dtype=np.float32), (0, 0), 0.8)
            tex *= np.float32(cfg.paper.texture_std / max(float(tex.std()), 1e-6))
            base = (cfg.paper.albedo * (1.0 + tex)) * (1.0 - 0.95 * marks)
            # the sheet's edge where the layout puts it (the canvas was rounded up to whole
            # px): the part of each border pixel outside the sheet is the table
            bg = cfg.camera.background / max(cfg.camera.exposure, 1.0)

            def cover(n: int, lo: float, hi: float) -> np.ndarray:
                c = np.arange(n, dtype=np.float64)
                return np.clip(np.minimum(c + 0.5, hi) - np.maximum(c - 0.5, lo), 0.0, 1.0)

            cov = np.outer(cover(sh, m + y0, m + y1), cover(sw, m + x0, m + x1))
            base = cov * base + (1.0 - cov) * bg
            self._cache[key] = base.astype(np.float32)
        refl = self._cache[key].copy()
        refl[m:m + h, m:m + w] *= 1.0 - ink
        pose = self.camera_pose(layout)
        M = self.reference_to_image(layout)
        canvas_to_img = M @ np.array([[1.0, 0, -m], [0, 1.0, -m], [0, 0, 1]])
        gkey = ("gain", pose.size)
        if gkey not in self._cache:
            self._cache[gkey] = lighting_gain(pose.size, ep.light_gradient,
                                              ep.light_direction_rad, cfg.camera.vignetting)
            self._cache[("maps", pose.size)] = (distortion_maps(pose.size, pose.K, cfg.camera.k1)
                                                if cfg.camera.k1 else None)
        img = form_image(refl, canvas_to_img, cfg.camera, self._cache[gkey], rng,
                         self._cache[("maps", pose.size)])
        H_true = np.linalg.inv(M)
        return img, H_true / H_true[2, 2], pose


def feed_for_scale(bp: BrushParams, brush: BrushConfig, px_per_mm: float) -> BrushParams:
    """The episode's brush at the speed it moves over a drawing of this scale.

    ``brush.feed_px_s > 0`` is a robot that plays the drawing's points at a fixed rate (the
    thesis's robot streamed its skeleton pixels): its speed in mm/s is then proportional to
    the drawing's mm per pixel, and so is the lag it leaves at stroke ends. The episode's
    random speed factor (``randomize.feed_rel``) is kept."""
    if brush.feed_px_s <= 0:
        return bp
    return replace(bp, feed_mm_s=bp.feed_mm_s * brush.feed_px_s / (px_per_mm * brush.feed_mm_s))


def _holder_paths(plan: DrawingPlan, bp: BrushParams, dt: float
                  ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray | None],
                             list[np.ndarray | None]]:
    """Each stroke's holder path (mm, one sample per ``dt``) and its z, rotation and pitch
    along it, time-parametrised with the brush's feed and acceleration."""
    ppm = plan.px_per_mm
    holders, zs, rots, pitches = [], [], [], []
    for tr in plan.trajectories():
        if not (np.all(np.isfinite(tr.points)) and np.all(np.isfinite(tr.z_mm))):
            raise InputError(f"plan: stroke {tr.stroke_id} has non-finite points or z")
        pts, (z, rot, pitch) = time_parametrize(tr.points / ppm, bp.feed_mm_s,
                                                bp.accel_mm_s2, dt, tr.z_mm,
                                                tr.rotation_deg, tr.pitch_deg)
        holders.append(pts)
        zs.append(z)
        rots.append(rot)
        pitches.append(pitch)
    return holders, zs, rots, pitches


def _depths(holders: list[np.ndarray], zs: list[np.ndarray], paper: HeightField,
            touch_mm: float, approach_mm: float, descent_mm: float) -> list[np.ndarray]:
    """Brush depth below the local paper surface along each holder path (pen-down ramped)."""
    if not holders:
        return []
    cut = np.cumsum([len(hd) for hd in holders])[:-1]
    surface = paper.sample(np.vstack(holders)) + touch_mm
    zs = [_descend(hd, z, approach_mm, descent_mm) for hd, z in zip(holders, zs)]
    return [hs - z for hs, z in zip(np.split(surface, cut), zs)]


def _descend(holder: np.ndarray, z: np.ndarray, approach_mm: float, descent_mm: float
             ) -> np.ndarray:
    """z along a stroke whose pen-down is a ramp: the brush arrives ``approach_mm`` above the
    nominal surface and reaches the planned z only ``descent_mm`` into the stroke, so a
    light stroke's ink starts late (more so on paper that sags) and a start elongated
    backwards starts its ramp earlier."""
    if descent_mm <= 0 or len(holder) < 2:
        return z
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(holder, axis=0), axis=1))])
    w = np.clip(1.0 - s / descent_mm, 0.0, 1.0)
    return z + w * (approach_mm - z)


def _concat_optional(arrays: list[np.ndarray | None], extra: list[int], lens: np.ndarray
                     ) -> np.ndarray | None:
    """Per-stroke optional angles laid end to end (neutral 0 where a stroke has none)."""
    if all(a is None for a in arrays):
        return None
    return np.concatenate([np.zeros(n) if a is None else _extend(a, x)
                           for a, x, n in zip(arrays, extra, lens)])


def _diff_within(p: np.ndarray, breaks: np.ndarray) -> np.ndarray:
    """Forward differences that do not cross stroke boundaries (first sample copies the next)."""
    d = np.zeros_like(p)
    d[1:] = p[1:] - p[:-1]
    first = np.flatnonzero(breaks)
    nxt = np.minimum(first + 1, len(p) - 1)
    ok = ~np.isin(nxt, first)  # a one-sample stroke has no next sample of its own
    d[first[ok]] = d[nxt[ok]]
    d[first[~ok]] = 0.0
    return d


def _extend(a: np.ndarray | None, extra: int) -> np.ndarray | None:
    """``a`` with its last value repeated ``extra`` times (the holder dwelling at the end)."""
    if a is None:
        return None
    return np.concatenate([a, np.repeat(a[-1:], extra)])


def _unit_or(*candidates: np.ndarray) -> np.ndarray:
    """Row-normalised first candidate; rows too short take the next usable one, else +x."""
    out = np.zeros_like(candidates[0])
    done = np.zeros(len(out), bool)
    for cand in candidates:
        n = np.linalg.norm(cand, axis=1)
        ok = (~done) & (n > 1e-6)
        out[ok] = cand[ok] / n[ok, None]
        done |= ok
    out[~done] = (1.0, 0.0)
    return out
