"""A stronger hand-made baseline: corrections proportional to what the camera measured.

- Δl at every unsatisfied node = the measured gap from where the ink stops to the planned
  end, plus a small margin (the rule uses a fixed 3 px whatever the gap).
- Δz from the measured width: the step that moves the executed/target width ratio to
  ``target_width_ratio`` along the width-vs-depth slope. The slope starts from the brush
  calibration (``robodraw calibrate`` output: width vs z, e.g.
  ``configs/calibration/sim_default.json``) at the current depth, divided by the target's
  line width, and is re-estimated by the secant of the last two executions, so it adapts to
  the episode's brush.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.obs import gap_elongation, glob, with_stroke_tail
from configs import CONFIG_DIR
from robodraw_core.errors import InputError
from robodraw_env.env import TARGET_WIDTH_SCALE_MM

DEFAULT_CALIBRATION = CONFIG_DIR / "calibration" / "sim_default.json"


def load_calibration(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(z_mm, width_mm) of a ``robodraw calibrate --json`` result, sorted by z."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
        z = np.asarray(d["z_mm"], float)
        w = np.asarray(d["width_mm"], float)
    except FileNotFoundError:
        raise InputError(f"{p}: calibration file not found") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{p}: not a calibration (needs z_mm and width_mm lists): {exc}") from None
    if z.shape != w.shape or z.size < 2 or not (np.all(np.isfinite(z)) and np.all(np.isfinite(w))):
        raise InputError(f"{p}: z_mm and width_mm must be finite lists of the same length >= 2")
    order = np.argsort(z)
    return z[order], w[order]


@dataclass
class ProportionalPolicy:
    dz_max_mm: float = 0.6
    dl_max_px: float = 6.0
    z_min_mm: float = -3.0
    z_max_mm: float = 0.5
    target_width_ratio: float = 1.1
    ratio_per_mm: float = -0.8  # d(width ratio)/dz: deeper (negative z) → wider
    gain: float = 0.8
    gap_margin_px: float = 1.0
    min_dl_px: float = 2.0
    broken_dz_mm: float = -0.4
    calibration: tuple[np.ndarray, np.ndarray] | None = None
    _prev: tuple[float, float] | None = field(default=None, repr=False)
    _slope: float = field(default=0.0, repr=False)

    @classmethod
    def for_env(cls, env: Any, calibration: str | Path | None = DEFAULT_CALIBRATION,
                **kwargs: Any) -> ProportionalPolicy:
        cfg = env.unwrapped.config
        cal = load_calibration(calibration) if calibration is not None else None
        return cls(dz_max_mm=cfg.dz_max_mm, dl_max_px=cfg.dl_max_px, z_min_mm=cfg.z_min_mm,
                   z_max_mm=cfg.z_max_mm, calibration=cal, **kwargs)

    def _calibrated_slope(self, z: float, target_width_mm: float) -> float | None:
        """d(width ratio)/dz from the calibration curve around ``z`` (None if unusable)."""
        if self.calibration is None or target_width_mm <= 0:
            return None
        zs, ws = self.calibration
        h = 0.3
        dw = (np.interp(z + h, zs, ws) - np.interp(z - h, zs, ws)) / (2 * h)
        s = float(dw / target_width_mm)
        return s if s < -0.05 else None

    def reset(self) -> None:
        self._prev = None
        self._slope = 0.0  # the first step takes the calibration's slope at its depth

    def get_state(self) -> dict[str, Any]:
        """The secant memory the next step reads (for a resumed run)."""
        return {"prev": None if self._prev is None else [float(v) for v in self._prev],
                "slope": float(self._slope)}

    def set_state(self, state: dict[str, Any]) -> None:
        prev = state.get("prev")
        self._prev = None if prev is None else (float(prev[0]), float(prev[1]))
        self._slope = float(state.get("slope", 0.0))

    def _dz(self, obs: dict[str, np.ndarray]) -> float:
        z = self.z_min_mm + glob(obs, "z") * (self.z_max_mm - self.z_min_mm)
        ratio = 2.0 * glob(obs, "width_ratio")
        target_mm = glob(obs, "target_width") * TARGET_WIDTH_SCALE_MM
        slope = self._slope or self._calibrated_slope(z, target_mm) or self.ratio_per_mm
        if self._prev is not None:
            z0, r0 = self._prev
            if abs(z - z0) > 1e-3 and ratio > 0.05 and r0 > 0.05:
                s = (ratio - r0) / (z - z0)
                if s < -0.05:  # physically consistent: deeper gives wider
                    slope = 0.5 * slope + 0.5 * s
        self._slope = slope
        self._prev = (z, ratio)
        too_thin, too_thick = glob(obs, "too_thin") > 0.5, glob(obs, "too_thick") > 0.5
        if ratio < 0.05:  # nothing measurable drawn yet (broken trace): a fixed step
            return self.broken_dz_mm
        dz = self.gain * (self.target_width_ratio - ratio) / slope
        if too_thin:
            dz = min(dz, -0.1)
        elif too_thick:
            dz = max(dz, 0.1)
        elif abs(self.target_width_ratio - ratio) < 0.1:
            dz = 0.0
        return float(dz)

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        n = obs["nodes"].shape[0]
        action = np.zeros(1 + n, np.float32)
        action[0] = self._dz(obs) / self.dz_max_mm
        action[1:] = gap_elongation(obs, self.dl_max_px, self.gap_margin_px, self.min_dl_px)
        return with_stroke_tail(np.clip(action, -1.0, 1.0), obs)
