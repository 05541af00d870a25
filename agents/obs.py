"""Reading the env's observation by feature name (so policies do not hard-code columns)."""

from __future__ import annotations

import numpy as np

from robodraw_env.env import GLOBAL_FEATURES, NODE_FEATURES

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
