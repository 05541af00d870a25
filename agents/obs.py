"""Reading the env's observation by feature name (so policies do not hard-code columns)."""

from __future__ import annotations

import numpy as np

from robodraw_env.env import GLOBAL_FEATURES, NODE_FEATURES
from robodraw_env.observation import END_SCALE_MM, stations_of, stroke_features

_N = {name: i for i, name in enumerate(NODE_FEATURES)}
_G = {name: i for i, name in enumerate(GLOBAL_FEATURES)}


def glob(obs: dict[str, np.ndarray], name: str) -> float:
    return float(obs["globals"][_G[name]])


def node_col(obs: dict[str, np.ndarray], name: str) -> np.ndarray:
    return np.asarray(obs["nodes"][:, _N[name]], np.float64)


def unsquash(y: float) -> float:
    """Inverse of the env's x / (1 + x) squashing."""
    y = min(max(y, 0.0), 1.0 - 1e-6)
    return y / (1.0 - y)


def stroke_col(obs: dict[str, np.ndarray], name: str) -> np.ndarray:
    """A column of the per-stroke table (``DrawFaithful-v0``), by name."""
    table = np.asarray(obs["strokes"], np.float64)
    names = stroke_features(stations_of(table.shape[1]))
    return table[:, names.index(name)]


def stroke_ends(obs: dict[str, np.ndarray], which: str) -> tuple[np.ndarray, np.ndarray]:
    """(signed error in mm, past the target's tip positive; node slot, −1 for none) of every
    stroke's ``which`` end ("start" or "end"), decoded from the per-stroke table."""
    n = obs["nodes"].shape[0]
    err_mm = (stroke_col(obs, f"{which}_error") - 0.5) * 2.0 * END_SCALE_MM
    slot = np.rint(stroke_col(obs, f"{which}_slot") * (n + 1)).astype(int) - 1
    return err_mm, slot


def stroke_stations(obs: dict[str, np.ndarray], prefix: str) -> np.ndarray:
    """(s_max, K) of the per-stroke table's station columns ``lateral`` or ``offset``."""
    table = np.asarray(obs["strokes"], np.float64)
    k = stations_of(table.shape[1])
    names = stroke_features(k)
    first = names.index(f"{prefix}_0")
    return table[:, first:first + k]


def with_stroke_tail(action: np.ndarray, obs: dict[str, np.ndarray]) -> np.ndarray:
    """``action`` (Δz, Δl per node) padded with zero stroke-level corrections where the env
    has them (``action="strokes"``): a corrector that only uses the thesis's levers acts on
    the faithful task unchanged."""
    if "strokes" not in obs:
        return action
    table = np.asarray(obs["strokes"])
    tail = np.zeros(table.shape[0] * (1 + stations_of(table.shape[1])), action.dtype)
    return np.concatenate([action, tail])


def gap_elongation(obs: dict[str, np.ndarray], dl_max_px: float, margin_px: float,
                   min_px: float, gain: float = 1.0) -> np.ndarray:
    """Δl per node slot in action units: ``gain`` × the measured gap + ``margin_px`` (at
    least ``min_px``) at every present node that is open or uncovered, 0 elsewhere."""
    present = node_col(obs, "present") > 0.5
    bad = node_col(obs, "ok") < 1.0 - 1e-6
    gap_px = node_col(obs, "gap") * 2.0 * dl_max_px
    dl = np.maximum(gain * gap_px + margin_px, min_px)
    return np.where(present & bad, dl / dl_max_px, 0.0)
