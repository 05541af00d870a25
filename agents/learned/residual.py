"""A learned residual on the ILC corrector: ILC's action plus small corrections that a
handful of learned weights compute from what the observation shows.

Residual policy learning (Silver et al. 2018, "Residual Policy Learning"; Johannink et al.
2019, "Residual Reinforcement Learning for Robot Control"): the hand-made controller does what
it already does well, and the learned part only has to find what it misses. With all weights
zero the policy *is* ILC, so training starts from the best hand-made corrector of the
faithful task instead of from scratch, and a few dozen weights can be fitted on the tuft itself
(:mod:`agents.learned.residual_train`, derivative-free) where an SB3 network of the 409-element
action would need far more episodes than the 2 cores give.

Three heads, each a weighted sum of named features squashed by ``tanh`` into a fixed bound
(so no weight can send more than the bound, whatever the input):

- ``depth``: Δz added to ILC's global depth step (mm);
- ``ends``: Δl added at every free end of a stroke (mm along its tangent) — e.g. a stroke about
  to be pressed deeper grows longer at its ends by itself;
- ``lateral``: the log of a gain on ILC's lateral update of each stroke (an update that keeps
  overshooting wants less, a stubborn offset more).

The features are scale-free (mm, ratios, fractions of the budget), so the same weights act on
any canvas and slot count; on ``action="junctions"`` envs (the thesis's task) only the depth
and the ends heads act, through ILC's thesis-task action.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.ilc import ILCPolicy
from agents.obs import glob, node_col, stroke_col, stroke_ends, stroke_stations
from robodraw_core.errors import InputError
from robodraw_env.observation import TARGET_WIDTH_SCALE_MM, stations_of

#: head → (its features, in weight order; the bound of its output)
HEADS: dict[str, tuple[tuple[str, ...], float]] = {
    "depth": (("bias", "width_gap", "too_thin", "iteration"), 0.6),
    "ends": (("bias", "width_gap_mm", "planned_dz_mm", "end_error_mm"), 1.5),
    "lateral": (("bias", "rms_lateral_mm", "width_gap"), 0.7),
}
KIND = "residual_ilc"


def n_weights() -> int:
    return sum(len(f) for f, _ in HEADS.values())


def split_weights(theta: np.ndarray) -> dict[str, np.ndarray]:
    """The flat weight vector → one array per head, in :data:`HEADS` order."""
    theta = np.asarray(theta, float).reshape(-1)
    if theta.size != n_weights():
        raise InputError(f"residual weights: expected {n_weights()} values, got {theta.size}")
    out, i = {}, 0
    for name, (feats, _) in HEADS.items():
        out[name] = theta[i:i + len(feats)]
        i += len(feats)
    return out


@dataclass
class ResidualILCPolicy:
    """ILC plus the learned residual (``weights``: one array per head, :data:`HEADS`)."""

    ilc: ILCPolicy
    weights: dict[str, np.ndarray]
    record: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def for_env(cls, env: Any, theta: np.ndarray | None = None,
                record: dict[str, Any] | None = None) -> ResidualILCPolicy:
        w = split_weights(np.zeros(n_weights()) if theta is None else theta)
        return cls(ILCPolicy.for_env(env), w, dict(record or {}))

    @classmethod
    def load(cls, path: str | Path, env: Any) -> ResidualILCPolicy:
        """A model file written by :func:`agents.learned.residual_train.train_residual`."""
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{p}: cannot read a residual model ({exc})") from None
        if not isinstance(data, dict) or data.get("kind") != KIND:
            raise InputError(f"{p}: not a residual ILC model (expected \"kind\": \"{KIND}\", "
                             f"got {data.get('kind') if isinstance(data, dict) else type(data).__name__!r})")
        heads = data.get("heads")
        if not isinstance(heads, dict) or set(heads) != set(HEADS):
            raise InputError(f"{p}: field 'heads': expected {sorted(HEADS)}, got "
                             f"{sorted(heads) if isinstance(heads, dict) else heads!r}")
        theta = []
        for name, (feats, _) in HEADS.items():
            h = heads[name]
            if not isinstance(h, dict) or list(h.get("features", [])) != list(feats):
                raise InputError(f"{p}: heads.{name}.features: expected {list(feats)}, got "
                                 f"{h.get('features') if isinstance(h, dict) else h!r}")
            try:
                w = np.asarray(h.get("weights", []), float)
            except (TypeError, ValueError):
                w = np.array([np.nan])
            if w.shape != (len(feats),) or not np.all(np.isfinite(w)):
                raise InputError(f"{p}: heads.{name}.weights: expected {len(feats)} finite "
                                 f"numbers, got {h.get('weights')!r}")
            theta.append(w)
        return cls.for_env(env, np.concatenate(theta), data)

    # --- the Policy protocol -----------------------------------------------------------------
    def reset(self) -> None:
        self.ilc.reset()

    def get_state(self) -> dict[str, Any]:
        return self.ilc.get_state()

    def set_state(self, state: dict[str, Any]) -> None:
        self.ilc.set_state(state)

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        base = self.ilc.predict(obs, deterministic)
        return np.clip(base + self.residual(obs, base), -1.0, 1.0).astype(np.float32)

    # --- the residual ------------------------------------------------------------------------
    def _head(self, name: str, x: np.ndarray) -> np.ndarray:
        """bound · tanh(x · w) for feature rows ``x`` (..., n_features)."""
        return HEADS[name][1] * np.tanh(x @ self.weights[name])

    def residual(self, obs: dict[str, np.ndarray], base: np.ndarray) -> np.ndarray:
        """The learned part, in action units, for an observation and ILC's action on it."""
        il = self.ilc
        out = np.zeros_like(base, dtype=np.float64)
        n = obs["nodes"].shape[0]
        ratio = 2.0 * glob(obs, "width_ratio")
        if "strokes" in obs:
            ratio = il.stroke_width_ratio(obs, ratio)
        width_gap = float(np.clip(1.0 - ratio, -1.0, 1.0))
        g = np.array([1.0, width_gap, glob(obs, "too_thin"), glob(obs, "iteration")])
        dz_res = float(self._head("depth", g))
        out[0] = dz_res / il.dz_max_mm
        dz_global = float(base[0]) * il.dz_max_mm + dz_res
        if "strokes" not in obs:
            return out
        present = stroke_col(obs, "present") > 0.5
        measured = present & (stroke_col(obs, "measured") > 0.5)
        r = 2.0 * stroke_col(obs, "width_ratio")
        wt = stroke_col(obs, "target_width") * TARGET_WIDTH_SCALE_MM
        gap_i = np.where(measured & (r > 0.05), np.clip(1.0 - r, -1.0, 1.0), width_gap)
        s = obs["strokes"].shape[0]
        k = stations_of(obs["strokes"].shape[1])
        tail = base[1 + n:].reshape(s, 1 + k)
        dz_own = tail[:, 0] * il.dz_stroke_max_mm
        # --- ends: at each free end of a present stroke
        free = node_col(obs, "kind") > 0.5
        mm_per_px = np.maximum(stroke_col(obs, "mm_per_px"), 1e-6)
        for which in ("start", "end"):
            err_mm, slot = stroke_ends(obs, which)
            err_mm = np.clip(err_mm, -3.0, 3.0)
            for i in np.flatnonzero(present & (slot >= 0) & (slot < n)):
                j = int(slot[i])
                if not free[j]:
                    continue
                x = np.array([1.0, gap_i[i] * wt[i], dz_global + dz_own[i], err_mm[i]])
                out[1 + j] += float(self._head("ends", x)) / mm_per_px[i] / il.dl_max_px
        # --- lateral: a gain on ILC's update of each measured stroke
        lat = (stroke_stations(obs, "lateral") - 0.5) * 2.0 * il.lateral_max_mm
        rms = np.sqrt(np.mean(lat ** 2, axis=1))
        x = np.stack([np.ones(s), rms, gap_i], axis=1)
        gain = np.exp(self._head("lateral", x))
        du = tail[:, 1:]
        res = np.zeros_like(tail)
        res[:, 1:] = np.where(measured[:, None], (gain[:, None] - 1.0) * du, 0.0)
        out[1 + n:] = res.reshape(-1)
        return out


def to_json(theta: np.ndarray, record: dict[str, Any]) -> dict[str, Any]:
    """A model file's content: the weights by head and feature, and the training record."""
    w = split_weights(theta)
    heads = {name: {"features": list(feats), "bound": bound,
                    "weights": [round(float(v), 6) for v in w[name]]}
             for name, (feats, bound) in HEADS.items()}
    return {"kind": KIND, "heads": heads, **record}
