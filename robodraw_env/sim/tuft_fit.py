"""Fit the tuft to a real brush from one photographed calibration sheet (real2sim).

The measurements of :mod:`robodraw_env.sim.tuft_sheet` (widths, end offsets, lateral shifts
and the inset in bends, per depth) are matched by simulating the same sheet with a candidate
brush on the twin (flat paper, no camera) and measuring it the same way.

Why CMA-ES (``cma``) and not a gradient method: the simulated measurements are pixel-quantised
and the tuft's stick–slip friction makes them piecewise flat in the parameters, so finite
differences see steps, not slopes; CMA-ES needs only rankings, tolerates the paper's noise
in the measurements, and with a start from the closed forms (width law by least squares, the
lean from the lateral shifts) converges in ~150 sheets (≈ 1 minute on 2 cores).

Only ratios to the bristle stiffness are observable from kinematics; the stiffness is still
fitted (it sets how quickly the chain follows a bend), together with the friction, preload,
viscous drag, the belly's contact span, the width law and the lean (size and direction).
The bleed stays at the configured value: on paper it is one with the tip width.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from robodraw_core.errors import InputError
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig, SimConfig
from robodraw_env.sim.tuft_sheet import SheetMeasures, TuftSheet, measure, sheet_plan
from robodraw_env.sim.twin import TwinExecutor, mean_brush

#: fitted parameters: name → (low, high) of the log range searched
LOG_PARAMS: dict[str, tuple[float, float]] = {
    "width_tip_mm": (0.05, 1.5),
    "width_per_mm": (0.25, 2.5),
    "contact_span_mm": (0.3, 4.0),
    "friction_coeff": (0.05, 2.0),
    "preload_N": (0.003, 0.3),
    "stiffness_N_m": (5.0, 80.0),
    "drag_Ns_m_per_mm": (0.05, 5.0),
}
#: the prior's spread (log) of each parameter about the library's mean brush: one sheet on
#: uneven paper measures widths to ~0.2 mm, so without a prior a fit chases the paper's bumps
PRIOR_LOG_SD: dict[str, float] = {
    "width_tip_mm": 0.5, "width_per_mm": 0.3, "contact_span_mm": 0.4, "friction_coeff": 0.4,
    "preload_N": 0.5, "stiffness_N_m": 0.4, "drag_Ns_m_per_mm": 0.5,
}
LEAN_MAX = 1.0  # mm of lean per mm of depth, each component
#: residual scales (mm): the spread a quantity shows over a sheet of uneven paper
SCALES = {"width": 0.08, "end_offset": 0.15, "lateral": 0.06, "arc_inset": 0.06}
MIN_COVERAGE = 0.95


@dataclass
class TuftFit:
    """The fitted brush, its fit error per measured quantity (rms, mm) and the effort."""

    brush: BrushParams
    errors_mm: dict[str, float]
    loss: float
    evaluations: int
    seconds: float
    start: dict[str, float]

    def fitted_values(self) -> dict[str, float]:
        d = self.brush.as_dict()
        keys = (*LOG_PARAMS, "lean_mm_per_mm", "lean_dir_rad")
        return {k: float(d[k]) for k in keys}

    def to_dict(self) -> dict[str, Any]:
        return {"brush": {k: round(v, 5) for k, v in self.fitted_values().items()},
                "errors_mm": {k: round(v, 4) for k, v in self.errors_mm.items()},
                "loss": round(self.loss, 4), "evaluations": self.evaluations,
                "seconds": round(self.seconds, 1), "optimiser": "CMA-ES (cma)"}

    def write_yaml(self, path: str | Path, extra: dict[str, Any] | None = None) -> None:
        """The fitted brush as a YAML file ``robodraw run --twin`` and the env read."""
        import yaml

        doc = {"brush": {k: round(v, 6) for k, v in self.fitted_values().items()},
               "fit": {**self.to_dict(), **(extra or {})}}
        doc["fit"].pop("brush")
        Path(path).write_text("# the brush twin: tuft parameters fitted to a calibration sheet "
                              "(robodraw calibrate --fit-tuft)\n"
                              + yaml.safe_dump(doc, sort_keys=False))


def to_unit(values: dict[str, float]) -> np.ndarray:
    """Parameters → the unit cube CMA-ES searches (log ranges; the lean as its 2 components)."""
    x = [(np.log(np.clip(values[k], lo, hi)) - np.log(lo)) / (np.log(hi) - np.log(lo))
         for k, (lo, hi) in LOG_PARAMS.items()]
    lx = values["lean_mm_per_mm"] * np.cos(values["lean_dir_rad"])
    ly = values["lean_mm_per_mm"] * np.sin(values["lean_dir_rad"])
    x += [0.5 + 0.5 * np.clip(lx / LEAN_MAX, -1, 1), 0.5 + 0.5 * np.clip(ly / LEAN_MAX, -1, 1)]
    return np.clip(np.asarray(x, float), 0.0, 1.0)


def from_unit(x: np.ndarray) -> dict[str, float]:
    out = {k: float(np.exp(np.log(lo) + np.clip(u, 0, 1) * (np.log(hi) - np.log(lo))))
           for (k, (lo, hi)), u in zip(LOG_PARAMS.items(), x)}
    lx, ly = (2.0 * np.clip(x[-2:], 0, 1) - 1.0) * LEAN_MAX
    out["lean_mm_per_mm"] = float(np.hypot(lx, ly))
    out["lean_dir_rad"] = float(np.arctan2(ly, lx))
    return out


def simulate_sheet(brush: BrushParams, sheet: TuftSheet, config: SimConfig | None = None
                   ) -> SheetMeasures:
    """The sheet drawn by the twin with ``brush``, measured from its ink."""
    twin = TwinExecutor(brush, config)
    rng = np.random.default_rng(0)
    twin.reset(rng)
    ex = twin.execute(sheet_plan(sheet), rng)
    assert ex.ink is not None
    return measure(np.clip(ex.ink / max(brush.ink_density, 1e-6), 0.0, 1.0), sheet)


def residuals(pred: SheetMeasures, meas: SheetMeasures) -> dict[str, np.ndarray]:
    """Per quantity, (predicted − measured) in mm where both are measurable and the
    measured stroke is whole (a broken trace measures the paper, not the brush)."""
    pv, mv = pred.vector(), meas.vector()
    out = {}
    for name, m in mv.items():
        kind = name.split(".")[1] if "." in name else "arc"
        cover = np.asarray(meas.coverage[kind], float)
        ok = np.isfinite(m) & np.isfinite(pv[name]) & (cover >= MIN_COVERAGE)
        out[name] = (pv[name] - m)[ok]
    return out


def loss_of(res: dict[str, np.ndarray]) -> float:
    """Soft-L1 (robust: a bump in the board spoils one stroke, not the fit) of the scaled
    residuals, a mean per quantity so each feature kind weighs the same."""
    total = 0.0
    for name, r in res.items():
        s = SCALES[name.split(".")[0]]
        if len(r):
            z = (r / s) ** 2
            total += float(np.mean(2.0 * (np.sqrt(1.0 + z) - 1.0)))
        else:
            total += 4.0  # a quantity the candidate cannot show at all
    return total


def rms_errors(res: dict[str, np.ndarray]) -> dict[str, float]:
    groups: dict[str, list[np.ndarray]] = {}
    for name, r in res.items():
        groups.setdefault(name.split(".")[0], []).append(r)
    return {g: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) if sum(map(len, v)) else
            float("nan") for g, v in groups.items()}


def start_values(meas: SheetMeasures, base: BrushParams, touch_mm: float) -> dict[str, float]:
    """Closed-form start: width law from the straight strokes (least squares in depth), the
    lean from the lateral shifts (horizontal → its y part, vertical → its x part), the rest
    from ``base``."""
    z = np.asarray(meas.z_mm, float)
    p = -z + touch_mm
    vals = {k: float(getattr(base, k)) for k in LOG_PARAMS}
    vals["lean_mm_per_mm"], vals["lean_dir_rad"] = base.lean_mm_per_mm, base.lean_dir_rad
    ws, ps = [], []
    for k in ("right", "left", "down"):
        w = np.asarray(meas.width[k], float)
        ok = np.isfinite(w) & (np.asarray(meas.coverage[k]) >= MIN_COVERAGE)
        ws.append(w[ok])
        ps.append(p[ok])
    w, pp = np.concatenate(ws), np.concatenate(ps)
    if len(w) >= 3 and np.ptp(pp) > 0:
        b, a = np.polyfit(pp, w, 1)
        if b > 0:
            vals["width_per_mm"] = float(b)
            vals["width_tip_mm"] = float(max(a - base.bleed_mm, 0.06))

    def slope(k: str) -> float:
        y = np.asarray(meas.lateral[k], float)
        ok = np.isfinite(y) & (np.asarray(meas.coverage[k]) >= MIN_COVERAGE)
        return float(np.sum(p[ok] * y[ok]) / max(np.sum(p[ok] ** 2), 1e-9)) if ok.sum() else 0.0

    ly = 0.5 * (slope("right") + slope("left"))
    lx = slope("down")
    vals["lean_mm_per_mm"] = float(np.hypot(lx, ly))
    vals["lean_dir_rad"] = float(np.arctan2(ly, lx))
    return vals


def _match_offsets(start: dict[str, float], meas: SheetMeasures, sheet: TuftSheet,
                   config: SimConfig, brush_of: Any, rounds: int = 2
                   ) -> tuple[dict[str, float], int]:
    """Scale the friction until the simulated end offsets match the measured ones on
    average (the offset grows about in proportion to it): a start CMA-ES need not find."""
    vals = dict(start)
    n = 0
    for _ in range(rounds):
        res = residuals(simulate_sheet(brush_of(vals), sheet, config), meas)
        n += 1
        offs = [r for k, r in res.items() if k.startswith("end_offset") and len(r)]
        if not offs:
            break
        mean_res = float(np.mean(np.concatenate(offs)))  # predicted − measured
        meas_mean = float(np.nanmean(np.concatenate([np.asarray(meas.end_offset[k], float)
                                                     for k in meas.end_offset])))
        pred_mean = meas_mean + mean_res
        if pred_mean <= 0.05 or meas_mean <= 0.05:
            break
        ratio = float(np.clip(meas_mean / pred_mean, 0.5, 2.0))
        lo, hi = LOG_PARAMS["friction_coeff"]
        vals["friction_coeff"] = float(np.clip(vals["friction_coeff"] * ratio, lo, hi))
        if abs(ratio - 1.0) < 0.05:
            break
    return vals, n


def fit_tuft(meas: SheetMeasures, sheet: TuftSheet | None = None,
             config: SimConfig | None = None, *, budget: int = 150, popsize: int = 10,
             sigma0: float = 0.12, seed: int = 0, max_seconds: float = 110.0) -> TuftFit:
    """CMA-ES over the tuft's parameters (see the module docstring) from the closed-form
    start; stops after ``budget`` simulated sheets or ``max_seconds``."""
    import cma

    sheet = sheet or TuftSheet(z_mm=tuple(meas.z_mm))
    config = config or SimConfig()
    bcfg: BrushConfig = config.brush
    base = BrushParams.from_config(bcfg)
    whole = sum(int(np.sum(np.asarray(c) >= MIN_COVERAGE)) for c in meas.coverage.values())
    if whole < 8:
        raise InputError(f"tuft fit: only {whole} whole test strokes on the sheet (at least 8 "
                         "are needed); is the sheet inked and the photo of it complete?")
    t0 = time.perf_counter()
    prior = {k: float(getattr(mean_brush(bcfg), k)) for k in LOG_PARAMS}

    def brush_of(vals: dict[str, float]) -> BrushParams:
        return replace(base, **vals)

    def penalty(vals: dict[str, float]) -> float:
        return float(sum(((np.log(vals[k]) - np.log(prior[k])) / sd) ** 2
                         for k, sd in PRIOR_LOG_SD.items()))

    def evaluate(x: np.ndarray) -> tuple[float, dict[str, np.ndarray]]:
        vals = from_unit(x)
        res = residuals(simulate_sheet(brush_of(vals), sheet, config), meas)
        return loss_of(res) + penalty(vals), res

    start = start_values(meas, base, bcfg.touch_mm)
    start, n = _match_offsets(start, meas, sheet, config, brush_of)
    x0 = to_unit(start)
    best_x, (best_loss, best_res) = x0, evaluate(x0)
    n += 1
    es = cma.CMAEvolutionStrategy(x0, sigma0, {"bounds": [0.0, 1.0], "popsize": popsize,
                                               "seed": seed + 1, "verbose": -9})
    while n < budget and not es.stop() and time.perf_counter() - t0 < max_seconds:
        xs = es.ask()
        scored = [evaluate(np.asarray(x)) for x in xs]
        n += len(xs)
        es.tell(xs, [s[0] for s in scored])
        for x, (lo, res) in zip(xs, scored):
            if lo < best_loss:
                best_x, best_loss, best_res = np.asarray(x), lo, res
    return TuftFit(brush_of(from_unit(best_x)), rms_errors(best_res), best_loss, n,
                   time.perf_counter() - t0, start)


def predicted_curves(brush: BrushParams, z_mm: tuple[float, ...] = (-0.3, -0.6, -0.9, -1.2,
                                                                  -1.5, -1.8, -2.1),
                     config: SimConfig | None = None) -> dict[str, np.ndarray]:
    """Width and end offset vs z (straight strokes, both directions, on flat paper, from the
    ink): what a twin predicts of a brush, compared against the true brush's in the sim test."""
    sheet = TuftSheet(z_mm=tuple(z_mm))
    m = simulate_sheet(brush, sheet, config)
    w = np.nanmean([m.width["right"], m.width["left"]], axis=0)
    off = np.nanmean([m.end_offset["right"], m.end_offset["left"]], axis=0)
    return {"z_mm": np.asarray(z_mm, float), "width_mm": w, "end_offset_mm": off}


def measure_capture(captured: np.ndarray, layout: Any, sheet: TuftSheet, method: str = "dlt",
                    H: np.ndarray | None = None) -> tuple[SheetMeasures | None, list[str],
                                                          dict[str, Any]]:
    """The sheet's measurements from a photo of it, or None and why it cannot be measured
    (marks not found, cut off, blurred, no ink). ``H`` (captured → sheet px) skips the
    rectification (the sim's ``oracle``)."""
    import cv2

    from robodraw_env.sim.calibration import commanded_reference, ink_mask
    from robodraw_env.sim.tuft_sheet import check_capture, soft_ink

    plan = sheet_plan(sheet)
    cap = np.asarray(captured)
    if cap.ndim not in (2, 3) or cap.size == 0 or min(cap.shape[:2]) < 32:
        return None, [f"not a picture: array of shape {cap.shape}"], {}
    grey = cap if cap.ndim == 2 else cv2.cvtColor(cap, cv2.COLOR_RGB2GRAY)
    info: dict[str, Any] = {}
    if H is None:
        from robodraw_env.vision.rectify import rectify

        try:
            rect = rectify(cap, commanded_reference(plan), layout=layout, method=method)
        except InputError as exc:
            return None, [f"not rectified: {exc}"], {}
        H = rect.H
        info["rectification"] = f"vision:{rect.method}"
    else:
        info["rectification"] = "oracle"
    h, w = plan.image_shape
    warped = cv2.warpPerspective(grey, H, (w, h), flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_REPLICATE)
    valid = cv2.warpPerspective(np.ones(grey.shape, np.uint8), H, (w, h),
                                flags=cv2.INTER_NEAREST, borderValue=0).astype(bool)
    mask = ink_mask(warped, stroke_px=6.0 * plan.px_per_mm) & valid
    reasons = check_capture(grey, warped, valid, plan, sheet, mask)
    if reasons:
        return None, reasons, info
    return measure(soft_ink(warped, mask, plan.px_per_mm), sheet), [], info


def fit_on_executor(executor: Any, rng: np.random.Generator, method: str = "dlt",
                    config: SimConfig | None = None, sheet: TuftSheet | None = None,
                    **fit_kw: Any) -> tuple[TuftFit | None, list[str]]:
    """Draw the sheet on ``executor`` (its current episode: the brush being fitted),
    photograph, measure and fit it; None and the reasons when the photo is refused."""
    sheet = sheet or TuftSheet()
    plan = sheet_plan(sheet)
    ex = executor.execute(plan, rng)
    if ex.aborted:
        return None, [f"the calibration sheet's execution was aborted: {ex.reason}"]
    H = ex.H_true if method == "oracle" else None
    meas, reasons, _ = measure_capture(ex.captured, ex.layout, sheet, method, H)
    if meas is None:
        return None, reasons
    try:
        return fit_tuft(meas, sheet, config, **fit_kw), []
    except InputError as exc:
        return None, [str(exc)]
