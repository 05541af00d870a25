"""The fast engine as a surrogate of the pymunk tuft, fitted to it.

``engine: fast`` integrates one bristle tip (``brush.simulate_fast``) and stamps footprints
stretched along the lag; it is ~20× cheaper than the tuft and trains policies
(``robodraw/DrawTrain-v0``). Its free constants are fitted here so that it draws what the
tuft draws: a calibration sheet of straight strokes at several depths plus strokes whose
depth varies along their length is executed by both engines on flat paper, and the
surrogate's friction scale and footprint stretch are chosen (Nelder–Mead) to match the
tuft's ink end gaps, mid-stroke lag and ink (IoU). ``robodraw calibrate --backend sim
--fit-surrogate`` prints the fit; the fitted values are the defaults of
``BrushConfig.surrogate_friction_x`` / ``surrogate_elongation``, and a test keeps the two
engines within a stated tolerance at varying depth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_env.sim.config import BrushConfig, PaperConfig, RandomizeConfig, SimConfig

PPM = 4.0  # px per mm of the comparison sheet (finer than the drawings)
DEPTHS = (-0.3, -0.6, -0.9, -1.2, -1.5, -1.8)


def comparison_plan() -> DrawingPlan:
    """Horizontal 30 mm strokes, one per depth, then two whose depth ramps along them."""
    strokes = []
    y = 8.0
    for i, z in enumerate(DEPTHS):
        pts = np.stack([np.linspace(10, 40, 61), np.full(61, y)], 1) * PPM
        strokes.append(Stroke(i, pts, z_mm=z))
        y += 7.0
    for k, (z0, z1) in enumerate(((-0.3, -1.8), (-1.8, -0.6))):
        pts = np.stack([np.linspace(10, 40, 61), np.full(61, y)], 1) * PPM
        strokes.append(Stroke(len(DEPTHS) + k, pts, z_mm=np.linspace(z0, z1, 61)))
        y += 7.0
    return DrawingPlan((int((y + 4) * PPM), int(55 * PPM)), PPM, strokes, source="surrogate-fit")


def flat_config(brush: BrushConfig, engine: str) -> SimConfig:
    return SimConfig(brush=replace(brush, engine=engine, lean_dir_rad=1.5708),  # type: ignore[arg-type]
                     paper=PaperConfig(height_std_mm=0.0, sheet_std_mm=0.0, tilt_mm_per_100mm=0.0),
                     randomize=RandomizeConfig(enabled=False), render_camera=False, supersample=2)


@dataclass
class EngineMeasure:
    """Per stroke of the comparison sheet: ink end gap (mm), mid lag (mm); and the ink."""

    end_gap_mm: np.ndarray
    lag_mm: np.ndarray
    ink: np.ndarray


def measure(brush: BrushConfig, engine: str) -> EngineMeasure:
    from robodraw_env.sim.sim_executor import SimExecutor

    plan = comparison_plan()
    ex = SimExecutor(flat_config(brush, engine))
    ex.reset(np.random.default_rng(0))
    e = ex.execute(plan, np.random.default_rng(1))
    ink = e.ink > 0.5
    gaps, lags = [], []
    for s, tip, hold in zip(plan.strokes, e.info["tip_paths_px"], e.info["holder_paths_px"]):
        row = int(round(s.points[0, 1]))
        band = ink[max(row - 12, 0):row + 13]
        cols = np.flatnonzero(band.any(axis=0))
        gaps.append((s.points[-1, 0] - (cols.max() + 0.5)) / PPM if len(cols) else np.nan)
        mid = len(hold) // 2
        lags.append(float(np.linalg.norm(hold[mid] - tip[mid])) / PPM)
    return EngineMeasure(np.array(gaps), np.array(lags), ink)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    u = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / u) if u else 1.0


@dataclass
class SurrogateFit:
    friction_x: float
    elongation: float
    end_gap_err_mm: float  # max |surrogate − tuft| over the sheet's strokes
    lag_err_mm: float
    ink_iou: float
    tuft: EngineMeasure
    fast: EngineMeasure

    def to_dict(self) -> dict[str, Any]:
        return {"surrogate_friction_x": round(self.friction_x, 4),
                "surrogate_elongation": round(self.elongation, 4),
                "end_gap_err_mm": round(self.end_gap_err_mm, 4),
                "lag_err_mm": round(self.lag_err_mm, 4), "ink_iou": round(self.ink_iou, 4),
                "tuft_end_gap_mm": np.round(self.tuft.end_gap_mm, 3).tolist(),
                "fast_end_gap_mm": np.round(self.fast.end_gap_mm, 3).tolist()}


def compare(brush: BrushConfig, tuft: EngineMeasure | None = None) -> SurrogateFit:
    """The surrogate (with ``brush``'s surrogate constants) against the tuft."""
    tuft = tuft or measure(brush, "tuft")
    fast = measure(brush, "fast")
    return SurrogateFit(brush.surrogate_friction_x, brush.surrogate_elongation,
                        float(np.nanmax(np.abs(fast.end_gap_mm - tuft.end_gap_mm))),
                        float(np.max(np.abs(fast.lag_mm - tuft.lag_mm))),
                        iou(fast.ink, tuft.ink), tuft, fast)


def fit_surrogate(brush: BrushConfig | None = None, max_evals: int = 60) -> SurrogateFit:
    """Choose the surrogate's friction scale and footprint stretch to match the tuft."""
    from scipy.optimize import minimize

    brush = brush or BrushConfig()
    tuft = measure(brush, "tuft")

    def loss(theta: np.ndarray) -> float:
        fx, el = float(np.exp(theta[0])), float(np.clip(theta[1], 0.0, 3.0))
        m = measure(replace(brush, surrogate_friction_x=fx, surrogate_elongation=el), "fast")
        g = np.nan_to_num(m.end_gap_mm - tuft.end_gap_mm, nan=5.0)
        return float(np.mean(g ** 2) + 0.25 * np.mean((m.lag_mm - tuft.lag_mm) ** 2)
                     + 4.0 * (1.0 - iou(m.ink, tuft.ink)))

    x0 = np.array([np.log(brush.surrogate_friction_x), brush.surrogate_elongation])
    res = minimize(loss, x0, method="Nelder-Mead",
                   options={"maxfev": max_evals, "xatol": 0.01, "fatol": 1e-4})
    fitted = replace(brush, surrogate_friction_x=float(np.exp(res.x[0])),
                     surrogate_elongation=float(np.clip(res.x[1], 0.0, 3.0)))
    return compare(fitted, tuft)
