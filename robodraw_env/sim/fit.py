"""Fit the brush model to measurements, so the sim can be matched to a real brush.

Two sources, as on the real rig:

* the calibration sheet (``calibration.calibrate``): width vs depth gives ``width_tip_mm`` and
  ``width_per_mm``; the end offset vs depth gives the friction (the tip stops r = μ k_n p / k
  short; the ink ends r (1 − e/2) − w/2 short, e = ``drag_elongation``);
* the under-glass footprint video (``footprint_video.characterize``) with its commanded
  trajectory: minor axis vs depth gives the width law, (major − minor) vs lag the drag
  elongation, and the centroids' lag behind the commanded path — a dynamic trajectory, fitted
  by simulating it — the friction, its preload, the viscous paper drag and the bristle damping.

Only ratios to the bristle stiffness k are observable from kinematics (no force sensor), so k
and k_n stay at their configured values and μ, N₀, c_v, c are fitted relative to them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from robodraw_core.errors import InputError
from robodraw_env.sim.brush import BrushParams, simulate_fast
from robodraw_env.sim.calibration import CalibrationResult
from robodraw_env.sim.config import BrushConfig
from robodraw_env.sim.footprint_video import FootprintReport, Trajectory, VideoSettings


@dataclass(frozen=True)
class BrushFit:
    """Fitted brush parameters (``None`` = not identifiable from this data) and the residual."""

    width_tip_mm: float | None = None
    width_per_mm: float | None = None
    friction_coeff: float | None = None
    preload_N: float | None = None
    drag_Ns_m_per_mm: float | None = None
    damping_Ns_m: float | None = None
    drag_elongation: float | None = None
    rms_mm: float = float("nan")
    n_points: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {k: (round(v, 5) if isinstance(v, float) else v) for k, v in asdict(self).items()}

    def apply(self, cfg: BrushConfig) -> BrushConfig:
        """``cfg`` with the fitted values substituted."""
        vals = {k: v for k, v in asdict(self).items()
                if v is not None and k not in ("rms_mm", "n_points")}
        return replace(cfg, **vals)


def fit_line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares y = a + b x; returns (a, b, rms)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        raise InputError(f"fit: need at least 2 valid points, got {int(ok.sum())}")
    A = np.column_stack([np.ones(ok.sum()), x[ok]])
    coef, *_ = np.linalg.lstsq(A, y[ok], rcond=None)
    rms = float(np.sqrt(np.mean((A @ coef - y[ok]) ** 2)))
    return float(coef[0]), float(coef[1]), rms


def fit_calibration(result: CalibrationResult, base: BrushConfig | None = None,
                    min_coverage: float = 0.95) -> BrushFit:
    """Width law and friction from a calibration sheet (depth = −z + touch: the paper's mean
    height is taken as z = 0; strokes broken by unevenness are left out)."""
    base = base or BrushConfig()
    z = np.asarray(result.z_mm, float)
    w = np.asarray(result.width_mm, float)
    off = np.asarray(result.end_offset_mm, float)
    p = -z + base.touch_mm
    cover = np.asarray(result.extras.get("coverage", np.ones(len(z))), float)
    # broken traces (uneven paper at shallow z) measure the paper, not the brush: leave them out
    use = (p > 0) & np.isfinite(w) & (w > 0) & (cover >= min_coverage)
    if use.sum() < 3:
        raise InputError(f"fit: only {int(use.sum())} unbroken test strokes (coverage >= "
                         f"{min_coverage}); calibrate with more or deeper z values")
    # the bleed is not separable from the tip width: report the tip width net of the config's
    a, b, rms_w = fit_line(p[use], w[use])
    width_tip = a - base.bleed_mm
    # ink end offset + w/2 = (1 - e/2) mu (N0 + k_n p) / k  (a line in p)
    wf = a + b * p
    y = off + wf / 2.0
    ok = use & np.isfinite(y)
    if ok.sum() < 3:
        raise InputError("fit: fewer than 3 strokes with a measurable end")
    c0, c1, rms_o = fit_line(p[ok], y[ok])
    shrink = max(1.0 - base.drag_elongation / 2.0, 1e-3)
    k = BrushParams.from_config(base).k
    if c1 <= 0 or b <= 0:
        raise InputError(f"fit: width ({b:+.3f} mm/mm) and end offset ({c1:+.3f} mm/mm) must "
                         "grow with depth; these measurements do not fit the brush model")
    mu = c1 / shrink * k / (base.normal_stiffness_N_mm * 1e6)
    n0 = max(c0, 0.0) / shrink * k / (mu * 1e6)
    return BrushFit(width_tip_mm=width_tip, width_per_mm=b, friction_coeff=mu, preload_N=n0,
                    rms_mm=float(np.hypot(rms_w, rms_o)), n_points=int(ok.sum()))


def fit_footprints(report: FootprintReport, traj: Trajectory, video: VideoSettings,
                   base: BrushConfig | None = None) -> BrushFit:
    """Width law, drag elongation, friction, drag and damping from a footprint video."""
    base = base or BrushConfig()
    if report.px_per_mm is None and video.px_per_mm is None:
        raise InputError("fit_footprints: the video's px_per_mm is needed")
    ppm = report.px_per_mm or video.px_per_mm
    frame_t = np.arange(len(report.frames)) / report.fps
    idx = np.minimum(np.searchsorted(traj.t_s, frame_t - 1e-9), len(traj.t_s) - 1)
    area = np.array([f["area"] for f in report.frames])
    cen = np.array([[f["cx"], f["cy"]] for f in report.frames])
    major = np.array([f["major"] for f in report.frames]) / ppm
    minor = np.array([f["minor"] for f in report.frames]) / ppm
    centre = np.array([video.width_px / 2.0, video.height_px / 2.0])
    tip_meas = (cen - centre) / ppm
    depth = -traj.z_mm + base.touch_mm
    seen = (area >= 12) & (depth[idx] > 0.1)
    if seen.sum() < 8:
        raise InputError(f"fit_footprints: only {int(seen.sum())} frames show a footprint")
    # width law: the minor axis is the width across the drag direction
    a, b, _ = fit_line(depth[idx][seen], minor[seen])
    lag_meas = np.linalg.norm(traj.xy_mm[idx] - tip_meas, axis=1)
    _, de_slope, _ = fit_line(lag_meas[seen], (major - minor)[seen])
    # dynamics: simulate the commanded trajectory, match the centroids
    p0 = BrushParams.from_config(base)

    def tips(theta: np.ndarray) -> np.ndarray:
        mu, cv, c, n0 = np.exp(theta)
        bp = replace(p0, friction_coeff=mu, drag_Ns_m_per_mm=cv, damping_Ns_m=c, preload_N=n0)
        return simulate_fast([traj.xy_mm], [depth], bp, traj.dt, settle_steps=0)[0][idx]

    def resid(theta: np.ndarray) -> np.ndarray:
        return (tips(theta) - tip_meas)[seen].ravel()

    x0 = np.log([base.friction_coeff, max(base.drag_Ns_m_per_mm, 1e-3),
                 max(base.damping_Ns_m, 1e-3), max(base.preload_N, 1e-3)])
    sol = least_squares(resid, x0, bounds=(np.log([1e-3, 1e-4, 1e-4, 1e-5]),
                                           np.log([5, 50, 50, 10])),
                        x_scale=1.0, diff_step=1e-3, max_nfev=80)
    mu, cv, c, n0 = np.exp(sol.x)
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    return BrushFit(width_tip_mm=a - base.bleed_mm, width_per_mm=b, friction_coeff=float(mu),
                    preload_N=float(n0), drag_Ns_m_per_mm=float(cv), damping_Ns_m=float(c),
                    drag_elongation=float(de_slope), rms_mm=rms, n_points=int(seen.sum()))
