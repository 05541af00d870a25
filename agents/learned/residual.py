"""A learned residual on the ILC corrector: ILC's action plus small corrections that a
handful of learned weights compute from what the observation shows.

Residual policy learning (Silver et al. 2018, "Residual Policy Learning"; Johannink et al.
2019, "Residual Reinforcement Learning for Robot Control"): the hand-made controller does what
it already does well, and the learned part only has to find what it misses. With all weights
zero the policy *is* ILC, so training starts from the best hand-made corrector of the
faithful task instead of from scratch, and a few dozen weights can be fitted on the tuft itself
(:mod:`agents.learned.residual_train`, derivative-free) where an SB3 network of the 409-element
action would need far more episodes than the 2 cores give.

Four heads, each a weighted sum of named features squashed by ``tanh`` into a fixed bound
(so no weight can send more than the bound, whatever the input):

- ``depth``: Δz added to ILC's global depth step (mm); its ``stuck_open`` feature marks a
  junction open with no gap at its ends, which only a deeper brush can join;
- ``ends``: Δl added at every free end of a stroke (mm along its tangent) — e.g. a stroke about
  to be pressed deeper grows longer at its ends by itself;
- ``lateral``: the log of a gain on ILC's lateral update of each stroke (an update that keeps
  overshooting wants less, a stubborn offset more);
- ``dl_gain``: the log of a gain on the base's Δl at each node slot (a base that elongates
  past what closes a junction draws ink outside the target, and loses F1). Its features
  include the depth step about to be executed (mm, negative is deeper), alone and at free
  ends: a deeper brush lays a longer footprint at a stroke's end by itself, so an end gap
  measured on a thin line asks for less elongation when the pen goes down with it.

The features are scale-free (mm, ratios, fractions of the budget), so the same weights act on
any canvas and slot count; on ``action="junctions"`` envs (the thesis's task) only the depth
and the Δl-gain heads act.

The base is ILC (``"base": "ilc"``, the default) or a saved slot model (``"base":
"agents/learned/models/slot_ppo.zip"``): the same residual, with the heads the
training chose (``heads`` in its config; the others are zero), corrects either.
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
    "depth": (("bias", "width_gap", "too_thin", "iteration", "late_gap", "stuck_open"), 0.6),
    "ends": (("bias", "width_gap_mm", "planned_dz_mm", "end_error_mm"), 1.5),
    "lateral": (("bias", "rms_lateral_mm", "width_gap"), 0.7),
    "dl_gain": (("bias", "free_end", "ok", "gap", "iteration", "planned_dz_mm",
                 "free_planned_dz_mm"), 1.0),
}
#: the heads of the first residual models (ILC's base, the faithful task)
ILC_HEADS = ("depth", "ends", "lateral")
#: features that are not zero where the drawing is on its target: a residual without them
#: (``fixed_point``) leaves the base's fixed point where it is, so it cannot drift an
#: accepted-looking drawing away (a gain on the base's update is zero there already)
OFF_TARGET = frozenset({("depth", "bias"), ("depth", "iteration"), ("ends", "bias")})


def free_mask(heads: tuple[str, ...], fixed_point: bool,
              features: tuple[str, ...] = ()) -> np.ndarray:
    """Which of the flat weights of ``heads`` a fit may move: all, or only ``features``
    ("head.feature"), less the ones off the target when ``fixed_point``."""
    known = {f"{h}.{f}" for h in heads for f in HEADS[h][0]}
    unknown = [f for f in features if f not in known]
    if unknown:
        raise InputError(f"residual features: unknown {unknown}, expected some of {sorted(known)}")
    return np.array([not (fixed_point and (h, f) in OFF_TARGET)
                     and (not features or f"{h}.{f}" in features)
                     for h in heads for f in HEADS[h][0]], bool)
KIND = "residual"
KINDS = (KIND, "residual_ilc")  # "residual_ilc": the first files, always on ILC
#: a file holding one residual model per task, keyed by :data:`TASKS`
BUNDLE_KIND = "residual_tasks"
#: every key :func:`bundle` writes
BUNDLE_KEYS = ("kind", "sources", "tasks")
#: the tasks an env poses (its ``action``): the thesis's junction-level corrections, or the
#: faithful task's stroke-level ones
TASKS = ("junctions", "strokes")


def task_of(env: Any) -> str:
    """The task an env poses: ``"strokes"`` where its observation has the per-stroke table
    (the faithful task, ``action="strokes"``), else ``"junctions"`` (the thesis's)."""
    spaces = getattr(env.observation_space, "spaces", {})
    return "strokes" if "strokes" in spaces else "junctions"


def bundle(models: dict[str, dict[str, Any]], sources: dict[str, str]) -> dict[str, Any]:
    """One file for both tasks: each task's residual model (the content of its own file,
    ``sources`` naming it), loaded by :meth:`ResidualILCPolicy.load` for the env's task."""
    unknown = sorted(set(models) - set(TASKS))
    if unknown or not models:
        raise InputError(f"residual bundle: tasks: expected some of {list(TASKS)}, got "
                         f"{sorted(models)}")
    for task, m in models.items():
        if not isinstance(m, dict) or m.get("kind") not in KINDS:
            raise InputError(f"residual bundle: {sources.get(task, task)}: not a residual "
                             f"model (kind {m.get('kind') if isinstance(m, dict) else m!r})")
    return dict(zip(BUNDLE_KEYS, (BUNDLE_KIND, {t: sources[t] for t in models},
                                   {t: models[t] for t in TASKS if t in models})))


def n_weights(heads: tuple[str, ...] | None = None) -> int:
    return sum(len(HEADS[h][0]) for h in (heads or tuple(HEADS)))


def split_weights(theta: np.ndarray, heads: tuple[str, ...] | None = None
                  ) -> dict[str, np.ndarray]:
    """The flat weight vector of ``heads`` (default: all, in :data:`HEADS` order) → one array
    per head of :data:`HEADS`; a head not in ``heads`` gets zeros (it does not act)."""
    heads = tuple(heads or HEADS)
    unknown = [h for h in heads if h not in HEADS]
    if unknown:
        raise InputError(f"residual heads: unknown {unknown}, expected some of {list(HEADS)}")
    theta = np.asarray(theta, float).reshape(-1)
    if theta.size != n_weights(heads):
        raise InputError(f"residual weights: expected {n_weights(heads)} values, got {theta.size}")
    out, i = {name: np.zeros(len(f)) for name, (f, _) in HEADS.items()}, 0
    for name in heads:
        k = len(HEADS[name][0])
        out[name] = theta[i:i + k]
        i += k
    return out


def read_heads(data: dict[str, Any], where: str) -> dict[str, np.ndarray]:
    """The heads of a residual model file: each named head's full weight vector (in
    ``HEADS`` order; a feature the file does not name is 0 — an older file), heads in
    ``HEADS`` order. The one reader of the format: loading and ``--resume`` both use it."""
    heads = data.get("heads")
    if not isinstance(heads, dict) or not heads or not set(heads) <= set(HEADS):
        raise InputError(f"{where}: field 'heads': expected some of {sorted(HEADS)}, got "
                         f"{sorted(heads) if isinstance(heads, dict) else heads!r}")
    out: dict[str, np.ndarray] = {}
    for name in (h for h in HEADS if h in heads):
        feats = HEADS[name][0]
        h = heads[name]
        got = list(h.get("features", [])) if isinstance(h, dict) else None
        # a file may name fewer features (in this order; an older file), the rest are 0
        if got is None or not got or [f for f in feats if f in got] != got:
            raise InputError(f"{where}: heads.{name}.features: expected some of {list(feats)} "
                             f"in that order, got {got if got is not None else h!r}")
        try:
            w = np.asarray(h.get("weights", []), float)
        except (TypeError, ValueError):
            w = np.array([np.nan])
        if w.shape != (len(got),) or not np.all(np.isfinite(w)):
            raise InputError(f"{where}: heads.{name}.weights: expected {len(got)} finite "
                             f"numbers, got {h.get('weights')!r}")
        full = np.zeros(len(feats))
        full[[feats.index(f) for f in got]] = w
        out[name] = full
    return out


def load_base(spec: str, env: Any, model_dir: Path | None = None) -> Any:
    """The base policy a residual corrects: ``None`` for ILC (the residual's own ILC acts),
    else the saved SB3 model at ``spec``: relative to ``model_dir`` (the residual's file), the
    working directory or the repository, the first that has it."""
    if spec == "ilc":
        return None
    from agents.learned.sb3_policy import SB3Policy

    p = Path(spec)
    if not p.is_absolute():
        here = [d / p for d in (model_dir, Path.cwd(), Path(__file__).resolve().parents[2])
                if d is not None]
        p = next((c for c in here if c.is_file()), p)
    pol = SB3Policy(p)
    pol.check_spaces(env)
    return pol


@dataclass
class ResidualILCPolicy:
    """A base corrector plus the learned residual (``weights``: one array per head,
    :data:`HEADS`). The base is ILC (``base`` None) or a saved model; ``ilc`` gives the
    action scales in either case."""

    ilc: ILCPolicy
    weights: dict[str, np.ndarray]
    record: dict[str, Any] = field(default_factory=dict)
    base: Any = None
    base_spec: str = "ilc"

    @classmethod
    def for_env(cls, env: Any, theta: np.ndarray | None = None,
                record: dict[str, Any] | None = None, base: str = "ilc",
                heads: tuple[str, ...] | None = None, model_dir: Path | None = None
                ) -> ResidualILCPolicy:
        heads = tuple(heads or HEADS)
        w = split_weights(np.zeros(n_weights(heads)) if theta is None else theta, heads)
        return cls(ILCPolicy.for_env(env), w, dict(record or {}),
                   load_base(base, env, model_dir), base)

    @classmethod
    def load(cls, path: str | Path, env: Any) -> ResidualILCPolicy:
        """A model file written by :func:`agents.learned.residual_train.train_residual`, or a
        bundle of one per task (``"kind": "residual_tasks"``, :func:`bundle`): the section
        for the task ``env`` poses (:func:`task_of`)."""
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{p}: cannot read a residual model ({exc})") from None
        where = str(p)
        if isinstance(data, dict) and data.get("kind") == BUNDLE_KIND:
            tasks = data.get("tasks")
            task = task_of(env)
            if not isinstance(tasks, dict) or task not in tasks:
                raise InputError(f"{p}: field 'tasks': expected a section for the env's task "
                                 f"{task!r} (one of {list(TASKS)}), got "
                                 f"{sorted(tasks) if isinstance(tasks, dict) else tasks!r}")
            data, where = tasks[task], f"{p}: tasks.{task}"
        if not isinstance(data, dict) or data.get("kind") not in KINDS:
            raise InputError(f"{where}: not a residual model (expected \"kind\": \"{KIND}\", "
                             f"got {data.get('kind') if isinstance(data, dict) else type(data).__name__!r})")
        read = read_heads(data, where)
        names = tuple(read)
        theta = [read[name] for name in names]
        base = data.get("base", "ilc")
        if not isinstance(base, str) or not base:
            raise InputError(f"{where}: field 'base': expected \"ilc\" or a model path, "
                             f"got {base!r}")
        return cls.for_env(env, np.concatenate(theta), data, base, names, p.parent)

    # --- the Policy protocol -----------------------------------------------------------------
    def reset(self) -> None:
        self.ilc.reset()
        if self.base is not None:
            self.base.reset()

    def get_state(self) -> dict[str, Any]:
        return self.ilc.get_state()  # a saved model base keeps no memory across executions

    def set_state(self, state: dict[str, Any]) -> None:
        self.ilc.set_state(state)

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        act = (self.ilc if self.base is None else self.base).predict(obs, deterministic)
        base = np.asarray(act, np.float64)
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
        it = glob(obs, "iteration")
        g = np.array([1.0, width_gap, glob(obs, "too_thin"), it, width_gap * it,
                      stuck_open(obs)])
        dz_res = float(self._head("depth", g))
        out[0] = dz_res / il.dz_max_mm
        dz_global = float(base[0]) * il.dz_max_mm + dz_res
        # --- Δl gain: on the base's elongation at every present node slot
        if np.any(self.weights["dl_gain"]):
            present_n = node_col(obs, "present") > 0.5
            kind = node_col(obs, "kind")
            x = np.stack([np.ones(n), kind, node_col(obs, "ok"), node_col(obs, "gap"),
                          np.full(n, glob(obs, "iteration")), np.full(n, dz_global),
                          kind * dz_global], axis=1)
            gain = np.exp(self._head("dl_gain", x))
            out[1:1 + n] += np.where(present_n, (gain - 1.0) * base[1:1 + n], 0.0)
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


def stuck_open(obs: dict[str, np.ndarray]) -> float:
    """1 when some junction is open while none of its ends shows a gap, else 0.

    Elongation closes a junction by running an end on across the gap it measures; a crossing
    with no end there, or ends that already reach, shows no gap, and only a wider line (a
    deeper brush) can join it. A base that elongates such a junction execution after
    execution never closes it: the depth head may press deeper there instead.
    """
    present = node_col(obs, "present") > 0.5
    junction = node_col(obs, "kind") < 0.5
    open_ = node_col(obs, "ok") < 0.5
    no_gap = node_col(obs, "gap") <= 1e-6
    return float(np.any(present & junction & open_ & no_gap))


def to_json(theta: np.ndarray, record: dict[str, Any], heads: tuple[str, ...] | None = None,
            base: str = "ilc") -> dict[str, Any]:
    """A model file's content: its base, the weights of ``heads`` by feature, and the
    training record."""
    heads = tuple(heads or HEADS)
    w = split_weights(theta, heads)
    out = {name: {"features": list(HEADS[name][0]), "bound": HEADS[name][1],
                  "weights": [round(float(v), 6) for v in w[name]]} for name in heads}
    return {"kind": KIND, "base": base, "heads": out, **record}
