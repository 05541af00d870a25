"""Iterative learning control (ILC) of the drawing: the same drawing executed again and again,
each trial's reference corrected from the last trial's measured error.

The update is the Q-filtered first-order law of Bristow, Tharayil & Alleyne ("A survey of
iterative learning control", IEEE Control Systems Magazine 2006), u_{k+1} = Q(u_k + L e_k),
applied per stroke in space rather than time (spatial ILC, as in printing):

- **path**: u = the stroke's lateral offset at its K stations, e = minus the measured lateral
  deviation of the executed centreline there; L = ``gain_lateral`` (the plant, ink position
  against path position, has a gain close to one, so 0 < L < 2 converges); Q smooths along
  the stroke (``q_smooth``: each station blended with its neighbours, so noise at one station
  does not kink the path) and forgets (``forget`` < 1 pulls the offset back towards the plan
  when the error is gone: robustness against a bias the sensor cannot see);
- **width**: each stroke's depth error from its measured width through the inverse of the
  brush's calibration curve Z(w) (width vs z, thesis Fig 4.14): Δz = L_w (Z(w_target) − Z(w));
  the median over strokes moves the global z, the rest each stroke's own Δz;
  k, the episode's brush against the calibrated one, is learned from the last two
  executions (a secant in the calibration's coordinates);
- **gaps**: Δl at every open junction and uncovered free end = L_g · measured gap + margin, the
  thesis's junction logic with the step measured rather than fixed (§5.2B).

On ``action="junctions"`` (the thesis's task) only the global Δz and Δl are used.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.obs import gap_elongation, glob, stroke_col, stroke_ends, stroke_stations
from agents.proportional import DEFAULT_CALIBRATION, load_calibration
from robodraw_env.observation import TARGET_WIDTH_SCALE_MM, stations_of


@dataclass
class ILCPolicy:
    # the env's scales (from its config)
    dz_max_mm: float = 4.5
    dl_max_px: float = 16.0
    z_min_mm: float = -4.0
    z_max_mm: float = 0.5
    dz_stroke_max_mm: float = 1.0
    dz_stroke_range_mm: float = 2.0
    lateral_max_mm: float = 3.5
    lateral_range_mm: float = 4.0
    # learning gains and the Q-filter: chosen on the val split (benchmarks/tune_ilc.py grid,
    # 16 episodes of DrawFaithful-v0; docs/fits/ilc_tuning_val.json)
    gain_lateral: float = 0.9
    gain_width: float = 0.7
    gain_width_learned: float | None = None  # once k is learned from a secant (None: gain_width)
    k_rate: float = 0.5  # how much of a new secant's k is taken (the rest: the old k)
    gain_gap: float = 0.9
    gap_margin_px: float = 1.0
    min_dl_px: float = 1.5
    q_smooth: float = 0.5
    forget: float = 1.0
    lateral_deadband_mm: float = 0.1  # below a third of a camera pixel: noise, not error
    depth_scaled_offsets: bool = False  # scale offsets with the depth (lean and drag grow with it)
    depth_touch_mm: float = 0.3  # depth counted from this far above z = 0
    width_deadband: float = 0.04  # relative width error left alone
    stroke_width_weight: float = 1.0  # 0: per-stroke Δz off (global z only)
    broken_dz_mm: float = -0.4  # nothing measurable drawn yet: a fixed step deeper
    broken_coverage: float = 0.9  # a stroke inked along less than this is broken
    broken_width_error: float = 0.3  # ... and waits for depth while the drawing is this much too thin
    over_deadband_mm: float = 0.3  # a free end this far past its tip is shortened
    learn_min_width_mm: float = 0.1  # k is learned only from executions at least this wide
    thin_min_dz_mm: float = -0.1  # thesis task: while "too thin", at least this step deeper
    junctions_width_ratio: float = 1.0  # thesis task: the width aimed at, × the target's
    junctions_gain_width: float = 1.0  # thesis task: the width gain
    min_slope_mm_per_mm: float = 0.15  # |dw/dz| floor: a flat calibration must not blow Δz up
    calibration: tuple[np.ndarray, np.ndarray] | None = None
    _prev: tuple[float, float] | None = field(default=None, repr=False)
    _k: float = field(default=1.0, repr=False)
    _k_learned: bool = field(default=False, repr=False)

    @classmethod
    def for_env(cls, env: Any, calibration: str | Path | None = DEFAULT_CALIBRATION,
                **kwargs: Any) -> ILCPolicy:
        c = env.unwrapped.config
        cal = load_calibration(calibration) if calibration is not None else None
        return cls(dz_max_mm=c.dz_max_mm, dl_max_px=c.dl_max_px, z_min_mm=c.z_min_mm,
                   z_max_mm=c.z_max_mm, dz_stroke_max_mm=c.dz_stroke_max_mm,
                   dz_stroke_range_mm=c.dz_stroke_range_mm, lateral_max_mm=c.lateral_max_mm,
                   lateral_range_mm=c.lateral_range_mm, calibration=cal, **kwargs)

    def reset(self) -> None:
        self._prev = None
        self._k = 1.0
        self._k_learned = False

    def learn_brush(self, z: float, width_mm: float) -> None:
        """The episode's brush against the calibrated one: k = the depth change the
        calibration predicts for the width change the last two executions showed, over the
        depth change made (k < 1: a softer brush, more depth for the same width). Blended
        (``k_rate`` of the new one), and only from a clear, physical answer (deeper gave wider)."""
        if self._prev is not None:
            z0, w0 = self._prev
            if (abs(z - z0) > 0.1 and min(width_mm, w0) > self.learn_min_width_mm
                    and abs(width_mm - w0) > 0.05):
                predicted = float(self.depth_for_width(width_mm) - self.depth_for_width(w0))
                k = predicted / (z - z0)
                if k > 0:
                    self._k = float(np.clip((1.0 - self.k_rate) * self._k + self.k_rate * k,
                                            0.2, 3.0))
                    self._k_learned = True
        self._prev = (z, width_mm)

    def get_state(self) -> dict[str, Any]:
        """What the next update depends on besides the observation (for a resumed run)."""
        return {"prev": None if self._prev is None else list(self._prev), "k": self._k,
                "k_learned": self._k_learned}

    def set_state(self, state: dict[str, Any]) -> None:
        self._prev = None if state.get("prev") is None else (float(state["prev"][0]),
                                                             float(state["prev"][1]))
        self._k = float(state.get("k", 1.0))
        self._k_learned = bool(state.get("k_learned", False))

    # --- the brush's width against depth ---------------------------------------------------
    def depth_for_width(self, width_mm: np.ndarray | float) -> np.ndarray:
        """The depth at which the calibrated brush draws ``width_mm`` (the inverse of thesis
        Fig 4.14's curve; linear beyond its ends). Used as differences only: the episode's
        brush is taken as the calibrated one shifted in depth (another paper height, another
        touch), so Δz = Z(w_target) − Z(w_measured) whatever the shift."""
        w = np.asarray(width_mm, float)
        if self.calibration is None:
            return -w / 0.8
        zs, ws = self.calibration
        order = np.argsort(-zs)  # from the lightest touch down
        depth = -zs[order]
        width = np.maximum.accumulate(ws[order])
        keep = np.r_[True, np.diff(width) > 1e-6]
        # the last depth that draws nothing is where the curve starts
        first = int(np.flatnonzero(width > 1e-6)[0]) if np.any(width > 1e-6) else 0
        keep[: max(first - 1, 0)] = False
        depth, width = depth[keep], width[keep]
        if len(width) < 2:
            return -w / 0.8
        lo = (depth[1] - depth[0]) / max(width[1] - width[0], 1e-6)
        hi = (depth[-1] - depth[-2]) / max(width[-1] - width[-2], 1e-6)
        hi = min(hi, 1.0 / self.min_slope_mm_per_mm)
        d = np.interp(w, width, depth)
        d = np.where(w < width[0], depth[0] + (w - width[0]) * lo, d)
        d = np.where(w > width[-1], depth[-1] + (w - width[-1]) * hi, d)
        return -d

    def depth_step(self, width_mm: np.ndarray, target_mm: np.ndarray) -> np.ndarray:
        """L_w · (Z(w_target) − Z(w)) / k: the learned change of depth for a measured width,
        through the calibration's inverse and the episode's brush factor k."""
        gain = (self.gain_width_learned if self._k_learned and self.gain_width_learned is not None
                else self.gain_width)
        return gain * (self.depth_for_width(target_mm) - self.depth_for_width(width_mm)) / self._k

    # --- the Q-filter ------------------------------------------------------------------------
    def q_filter(self, u: np.ndarray) -> np.ndarray:
        """Q along each row (a stroke's stations): blend with the neighbours' mean, then forget."""
        if u.shape[1] < 2 or self.q_smooth <= 0:
            return self.forget * u
        pad = np.pad(u, ((0, 0), (1, 1)), mode="edge")
        neigh = 0.5 * (pad[:, :-2] + pad[:, 2:])
        return self.forget * ((1.0 - self.q_smooth) * u + self.q_smooth * neigh)

    # --- the update --------------------------------------------------------------------------
    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        n = obs["nodes"].shape[0]
        z = self.z_min_mm + glob(obs, "z") * (self.z_max_mm - self.z_min_mm)
        target_mm = glob(obs, "target_width") * TARGET_WIDTH_SCALE_MM
        ratio = 2.0 * glob(obs, "width_ratio")
        if "strokes" in obs:  # the strokes' cross-sections: finer than the skeleton's median
            ratio = self.stroke_width_ratio(obs, ratio)
        self.learn_brush(z, ratio * target_mm)
        dl = self._dl(obs)
        if "strokes" not in obs:
            action = np.zeros(1 + n, np.float32)
            action[0] = self._global_dz(z, ratio, target_mm, obs) / self.dz_max_mm
            action[1:] = dl
            return np.clip(action, -1.0, 1.0)
        dz_global, dz_strokes, du = self._stroke_updates(obs, z, ratio, target_mm)
        dl = self._end_updates(obs, dl)
        table = obs["strokes"]
        k = stations_of(table.shape[1])
        tail = np.zeros((table.shape[0], 1 + k))
        tail[:, 0] = dz_strokes / self.dz_stroke_max_mm
        tail[:, 1:] = du / self.lateral_max_mm
        action = np.concatenate([[dz_global / self.dz_max_mm], dl, tail.reshape(-1)])
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    @staticmethod
    def stroke_width_ratio(obs: dict[str, np.ndarray], fallback: float) -> float:
        """The drawing's width ratio as the length-weighted mean over its measured, inked
        strokes (each a median of cross-sections), or ``fallback`` where none is."""
        ok = ((stroke_col(obs, "present") > 0.5) & (stroke_col(obs, "measured") > 0.5)
              & (stroke_col(obs, "coverage") > 0.5))
        if not ok.any():
            return fallback
        w = stroke_col(obs, "length")[ok]
        r = 2.0 * stroke_col(obs, "width_ratio")[ok]
        return float(np.sum(w * r) / max(np.sum(w), 1e-9))

    def _global_dz(self, z: float, ratio: float, target_mm: float,
                   obs: dict[str, np.ndarray], guards: bool = True) -> float:
        """Δz from the whole drawing's width. On the thesis's task (``guards``) it is the only
        depth lever and the aim is the thesis's criterion: a width of
        ``junctions_width_ratio`` × the target's (ink a little wider than the target covers it
        where the brush's lean puts it beside), with the step kept in the direction the
        thickness check asks; on the faithful task the aim is the target's width."""
        if ratio < 0.05 or target_mm <= 0:
            return self.broken_dz_mm
        aim = self.junctions_width_ratio if guards else 1.0
        err = aim - ratio
        gain = self.junctions_gain_width / self.gain_width if guards else 1.0
        dz = 0.0 if abs(err) < self.width_deadband else float(
            gain * self.depth_step(np.array(ratio * target_mm), np.array(aim * target_mm)))
        if guards and glob(obs, "too_thin") > 0.5:
            dz = min(dz, self.thin_min_dz_mm)
        elif guards and glob(obs, "too_thick") > 0.5:
            dz = max(dz, -self.thin_min_dz_mm)
        return dz

    def _dl(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Δl per node slot (action units): the measured gap, learned with ``gain_gap``."""
        return gap_elongation(obs, self.dl_max_px, self.gap_margin_px, self.min_dl_px,
                              self.gain_gap)

    def _end_updates(self, obs: dict[str, np.ndarray], dl: np.ndarray) -> np.ndarray:
        """Free ends, from the per-stroke table: an end past the target's tip is shortened
        by what it overshoots (L_g), and while the drawing is still far too thin the end of
        a stroke broken along its length is not elongated yet (its gap is the break, not
        the end: depth comes first). Once the depth is right, a stroke still broken (a stub
        too short for the brush to come down in) is elongated like any other."""
        dl = dl.copy()
        thin = 2.0 * glob(obs, "width_ratio") < 1.0 - self.broken_width_error
        present = stroke_col(obs, "present") > 0.5
        cov = stroke_col(obs, "coverage")
        mm_per_px = stroke_col(obs, "mm_per_px")
        n = len(dl)
        for which in ("start", "end"):
            err_mm, slot = stroke_ends(obs, which)
            for i in np.flatnonzero(present & (slot >= 0) & (slot < n)):
                ppm = 1.0 / max(mm_per_px[i], 1e-6)
                if err_mm[i] > self.over_deadband_mm:
                    dl[slot[i]] = min(dl[slot[i]], -self.gain_gap * (err_mm[i] - 0.5 * self.over_deadband_mm)
                                      * ppm / self.dl_max_px)
                elif thin and cov[i] < self.broken_coverage and dl[slot[i]] > 0:
                    dl[slot[i]] = 0.0
        return dl

    def _stroke_updates(self, obs: dict[str, np.ndarray], z: float, ratio: float,
                        target_mm: float) -> tuple[float, np.ndarray, np.ndarray]:
        """(global Δz, per-stroke Δz, per-stroke Δoffset at the stations), all mm."""
        present = stroke_col(obs, "present") > 0.5
        measured = present & (stroke_col(obs, "measured") > 0.5)
        wt = stroke_col(obs, "target_width") * TARGET_WIDTH_SCALE_MM
        r = stroke_col(obs, "width_ratio") * 2.0
        cov = stroke_col(obs, "coverage")
        # --- depth: the global z from the whole drawing's width (as on the thesis's task) ...
        dz_global = self._global_dz(z, ratio, target_mm, obs, guards=False)
        # ... and each stroke's own Δz from its own width; a stroke not measured keeps its own
        want = np.zeros(len(present))
        ok = measured & (r > 0.05) & (cov > 0.5)
        err = 1.0 - r
        step = self.depth_step(r * wt, wt)
        want[ok] = np.where(np.abs(err[ok]) < self.width_deadband, 0.0, step[ok])
        # each measured stroke's total depth moves by what it wants; the global z carries the
        # common part, so a stroke's own Δz is the difference (where the global z is held at
        # its bound, the strokes do not pay for it)
        applied = float(np.clip(z + dz_global, self.z_min_mm, self.z_max_mm)) - z
        dz_strokes = np.where(ok, self.stroke_width_weight * (want - applied), 0.0)
        # --- path: u_{k+1} = Q(u_k + L e_k), e = −(measured deviation)
        lat = (stroke_stations(obs, "lateral") - 0.5) * 2.0 * self.lateral_max_mm
        u = (stroke_stations(obs, "offset") - 0.5) * 2.0 * self.lateral_range_mm
        e = -np.where(np.abs(lat) < self.lateral_deadband_mm, 0.0, lat)
        u_next = self.q_filter(u + self.gain_lateral * e)
        if self.depth_scaled_offsets:
            # what displaces a pressed brush (the hairs' lean, the drag of a bend) grows with
            # how deep it is pressed: an offset learned at this depth is scaled to the next
            dz_own = (stroke_col(obs, "dz") - 0.5) * 2.0 * self.dz_stroke_range_mm
            now = np.maximum(-(z + dz_own), 0.0) + self.depth_touch_mm
            nxt = np.maximum(-(z + dz_global + dz_own + dz_strokes), 0.0) + self.depth_touch_mm
            u_next = u_next * np.clip(nxt / now, 0.5, 2.0)[:, None]
        du = np.where(measured[:, None], u_next - u, 0.0)
        return dz_global, dz_strokes, du
