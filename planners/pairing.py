"""Which arms of a junction continue each other: a pairing scorer fitted on the tune split.

The thesis pairs the cut ends at a junction by the cross angle alone (Eqn 3.3–3.5; the rule
pairing of ``planners.reconnect``, with the exit-tail rule of ``planners.extract``). An angle
cannot tell the 撇 that leaves a 横's start at 50° from a tick, nor a 横 that runs on into the
next stroke's start from one stroke: what tells them apart is the rest of the junction (is the
pair each other's best continuation, what the other arms do), the arms' lengths and widths and
the pen directions of the order rules. This module turns every candidate pair at a junction
into such features and scores it with a small network (one hidden layer, numpy only), fitted
by ``benchmarks/fit_pairing.py`` on the tune split's ground truth (two chain ends continue each
other where they lie on the same true stroke) and shipped as ``configs/pairing_model.json``.
Pairs are then taken greedily, most probable first, while the probability exceeds the model's
threshold.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from configs import CONFIG_DIR
from planners.extract_corners import pen_forward
from robodraw_core.errors import ConfigError

FEATURES = (
    "angle", "margin_min", "margin_max", "mutual_best", "rule_pair", "arms3", "arms4",
    "arms5", "len_min", "len_max", "free_count", "short_free", "width_ratio", "pen_path",
    "rest_angle", "rest_none", "horizontal", "vertical", "falls_left", "gap",
    "in_x", "in_y", "out_x", "out_y", "in_len", "out_len", "in_free", "out_free", "in_width",
    "out_width", "third_x", "third_y", "third_len", "third_free", "third_dev", "in_bend",
    "out_bend",
)
"""The candidate pair's features, in order (see :func:`pair_features`)."""


@dataclass(frozen=True)
class EndGeometry:
    """What the scorer reads of one cut chain end at a junction."""

    tangent: np.ndarray
    """Outward unit tangent (xy, pointing into the junction)."""
    xy: np.ndarray
    length: float
    """The chain's length in line widths."""
    free: bool
    """The chain's far end is a free end (not another junction)."""
    width: float
    """The chain's width near this end, in line widths."""
    bend: float = 0.0
    """Signed angle (rad, y down) from the chord 6 line widths back along the chain to the
    end tangent: how the arm curves into the junction (a 撇's sweep, a hook)."""


def _log_len(e: EndGeometry) -> float:
    """An arm's length (line widths), capped at 30 and log-scaled."""
    return float(np.log1p(min(e.length, 30.0)))


def _forward(v_xy: np.ndarray) -> bool:
    return pen_forward(np.asarray(v_xy, dtype=np.float64)[::-1])


def pair_features(ends: list[EndGeometry], ang: np.ndarray, i: int, j: int,
                  rule_pairs: set[tuple[int, int]]) -> np.ndarray:
    """Features of joining ends ``i`` and ``j`` (``ang``: the junction's cross-angle matrix in
    degrees, :func:`planners.reconnect.cross_angle_matrix`; ``rule_pairs``: the pairs the
    rule pairing makes, as a prior)."""
    n = len(ends)
    a, b = ends[i], ends[j]
    aij = float(ang[i, j])
    others_i = [float(ang[i, k]) for k in range(n) if k not in (i, j)]
    others_j = [float(ang[j, k]) for k in range(n) if k not in (i, j)]
    mi = (min(others_i) - aij) if others_i else 180.0
    mj = (min(others_j) - aij) if others_j else 180.0
    best_i = int(np.argmin(ang[i]))
    best_j = int(np.argmin(ang[j]))
    rest = [k for k in range(n) if k not in (i, j)]
    rest_ang = min((float(ang[p, q]) for p in rest for q in rest if p < q), default=180.0)
    la, lb = _log_len(a), _log_len(b)
    wa, wb = max(a.width, 0.05), max(b.width, 0.05)
    # a pen path in along one arm and out along the other, by the order rules
    pen = (_forward(b.tangent) and _forward(-a.tangent)) or \
        (_forward(a.tangent) and _forward(-b.tangent))
    line = b.tangent - a.tangent  # the continued line's direction (in along b, out along a)
    nl = float(np.linalg.norm(line))
    d = line / nl if nl > 1e-9 else np.array([1.0, 0.0])
    horiz = abs(float(d[0]))
    vert = abs(float(d[1]))
    falls_left = float(d[0] * d[1] < 0)  # a 撇's slant (y down)
    short_free = float((a.free and a.length < 3.0) or (b.free and b.length < 3.0))
    gap = float(np.linalg.norm(a.xy - b.xy))
    # the pair in a canonical order: "in" is the end on the left of the continued line
    e_in, e_out = (b, a) if (d[0] > 1e-9 or (abs(d[0]) <= 1e-9 and d[1] > 0)) else (a, b)
    # the other arm that continues the pair least (the stem of a T), relative to the line
    if rest:
        k3 = max(rest, key=lambda k: min(float(ang[i, k]), float(ang[j, k])))
        c = ends[k3]
        t3 = np.array([float(c.tangent @ d), float(c.tangent[1] * d[0] - c.tangent[0] * d[1])])
        third = [t3[0], t3[1], _log_len(c), float(c.free),
                 min(float(ang[i, k3]), float(ang[j, k3])) / 180.0]
    else:
        third = [0.0, 0.0, 0.0, 0.0, 0.0]
    return np.array([
        aij / 180.0, min(mi, mj) / 180.0, max(mi, mj) / 180.0,
        float(best_i == j and best_j == i), float((min(i, j), max(i, j)) in rule_pairs),
        float(n == 3), float(n == 4), float(n >= 5), min(la, lb), max(la, lb),
        float(a.free) + float(b.free), short_free, abs(float(np.log(wa / wb))), float(pen),
        rest_ang / 180.0, float(not rest), horiz, vert, falls_left, min(gap, 10.0) / 10.0,
        float(e_in.tangent[0]), float(e_in.tangent[1]), float(e_out.tangent[0]),
        float(e_out.tangent[1]), _log_len(e_in), _log_len(e_out), float(e_in.free),
        float(e_out.free),
        e_in.width, e_out.width, *third, e_in.bend, e_out.bend,
    ], dtype=np.float64)


@dataclass(frozen=True)
class PairingModel:
    """A one-hidden-layer network over standardised features: :data:`FEATURES` (the pairing),
    or ``names`` (the learned corners' ``planners.extract_corners.CORNER_FEATURES``)."""

    mean: np.ndarray
    scale: np.ndarray
    w1: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float
    threshold: float = 0.5
    meta: dict | None = None
    names: tuple[str, ...] = FEATURES

    def prob(self, x: np.ndarray) -> np.ndarray:
        z = (np.atleast_2d(x) - self.mean) / self.scale
        h = np.tanh(z @ self.w1 + self.b1)
        return 1.0 / (1.0 + np.exp(-(h @ self.w2 + self.b2)))

    def to_json(self) -> dict:
        return {"features": list(self.names), "mean": self.mean.tolist(),
                "scale": self.scale.tolist(), "w1": self.w1.tolist(), "b1": self.b1.tolist(),
                "w2": self.w2.tolist(), "b2": float(self.b2), "threshold": self.threshold,
                "meta": self.meta or {}}

    @classmethod
    def from_json(cls, d: dict, source: str = "pairing model",
                  names: tuple[str, ...] = FEATURES) -> PairingModel:
        if not isinstance(d, dict):
            raise ConfigError(f"{source}: expected a JSON object, got {type(d).__name__}")
        feats = d.get("features")
        if feats != list(names):
            raise ConfigError(f"{source}: features: expected {list(names)}, got {feats}")
        try:
            m = cls(np.asarray(d["mean"], float), np.asarray(d["scale"], float),
                    np.asarray(d["w1"], float), np.asarray(d["b1"], float),
                    np.asarray(d["w2"], float), float(d["b2"]), float(d.get("threshold", 0.5)),
                    d.get("meta"), tuple(names))
        except KeyError as e:
            raise ConfigError(f"{source}: missing key {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            raise ConfigError(f"{source}: expected numbers (lists of them) for the weights: "
                              f"{e}") from None
        k, h = len(names), m.w1.shape[-1] if m.w1.ndim == 2 else -1
        shapes = {"mean": (m.mean.shape, (k,)), "scale": (m.scale.shape, (k,)),
                  "w1": (m.w1.shape, (k, h)), "b1": (m.b1.shape, (h,)), "w2": (m.w2.shape, (h,))}
        for name, (got, want) in shapes.items():
            if got != want:
                raise ConfigError(f"{source}: {name}: expected shape {want}, got {got}")
        if not 0.0 < m.threshold < 1.0:
            raise ConfigError(f"{source}: threshold: expected in (0, 1), got {m.threshold}")
        return m


MODEL_FILE = "pairing_model.json"


@lru_cache(maxsize=8)
def load_model(path: str | None = None, default: str = MODEL_FILE,
               names: tuple[str, ...] = FEATURES, fit: str = "benchmarks/fit_pairing.py"
               ) -> PairingModel:
    """The shipped model ``configs/<default>`` (the pairing's, or with ``names`` and ``fit``
    the learned corners') or the one at ``path``."""
    p = Path(path) if path else CONFIG_DIR / default
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{p}: no model file (fit one: {fit})") from None
    except json.JSONDecodeError as e:
        raise ConfigError(f"{p}: not JSON: {e}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{p}: cannot read the model: {e}") from None
    return PairingModel.from_json(d, str(p), names)


def greedy_pairs(prob: np.ndarray, pairs: list[tuple[int, int]],
                 threshold: float) -> list[tuple[int, int]]:
    """Pairs taken most probable first, each end at most once, while above ``threshold``."""
    taken: set[int] = set()
    out = []
    for k in np.argsort(-prob, kind="stable"):
        i, j = pairs[int(k)]
        if prob[k] <= threshold:
            break
        if i in taken or j in taken:
            continue
        taken |= {i, j}
        out.append((i, j))
    return sorted(out)
