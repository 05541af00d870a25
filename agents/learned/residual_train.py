"""Fit the residual ILC's weights (:mod:`agents.learned.residual`) on the tuft itself, by
CMA-ES over whole episodes.

Why derivative-free and on the tuft: an episode's cost (executions until the faithful
criterion accepts) is a step function of the weights, there are only a dozen of them, and the
surrogate's answer to a stroke-level correction is not the tuft's — so the weights are fitted
where they will act. Every candidate of a generation runs the same episodes (common random
numbers: the differences between candidates are not drowned in the episodes' own spread), and
each generation draws new ones from the train split, so the weights cannot learn a few seeds.
The model file is written whole by :func:`train_residual`: weights, settings, seeds, command,
machine, wall time and the per-generation curve against ILC on the same episodes.
"""

from __future__ import annotations

import json
import os
import pickle
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.learned.residual import HEADS, ILC_HEADS, free_mask, n_weights, read_heads, to_json
from robodraw_core.errors import ConfigError, InputError

_WORKER: dict[str, Any] = {}


#: the keys of a residual model file, all written by :func:`train_residual` (with
#: :func:`agents.learned.residual.to_json`'s "kind", "base" and "heads")
RECORD_KEYS = ("kind", "base", "heads", "algo", "env_id", "config", "command", "wall_s",
               "machine", "episodes_run", "resumed_from", "curve", "validation", "stages")


@dataclass(frozen=True)
class ResidualTrainConfig:
    env_id: str = "robodraw/DrawFaithful-v0"
    env_kwargs: dict[str, Any] = field(default_factory=lambda: {"split": "train"})
    val_env_kwargs: dict[str, Any] = field(default_factory=lambda: {"split": "val"})
    generations: int = 12
    popsize: int = 8
    episodes: int = 8  # per candidate and generation (the same for every candidate)
    sigma0: float = 0.5
    val_episodes: int = 16
    val_seed: int = 7000
    fail_cost: float = 3.0  # a failed episode costs the budget plus this many executions
    f1_weight: float = 2.0  # cost −= this × final strict F1 (a tie-break: F1 moves ~0.01)
    # each execution past ``exec_target`` costs this much more (a median target of 2
    # executions is a threshold, not a mean: 0 leaves the cost linear)
    over_cost: float = 0.0
    exec_target: int = 2
    seed: int = 0
    workers: int = 1
    base: str = "ilc"  # the corrector the residual corrects: ILC or a saved slot model (.zip)
    heads: tuple[str, ...] = ILC_HEADS  # the heads fitted (the others stay zero)
    # further env settings merged onto env_kwargs and val_env_kwargs, episode k using variant
    # k mod len (e.g. both preliminary depths of the thesis task); () is env_kwargs alone
    variants: tuple[dict[str, Any], ...] = ()
    # fit only the features that vanish on the target (agents.learned.residual.OFF_TARGET)
    fixed_point: bool = False
    # "head.feature" to fit, () = all of heads; the rest keep their start (0, or the resumed file's)
    features: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("generations", "popsize", "episodes", "workers"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"residual training: {name} must be >= 1, got "
                                  f"{getattr(self, name)}")
        if self.popsize < 4:
            raise ConfigError(f"residual training: popsize must be >= 4 (CMA-ES), got {self.popsize}")
        if self.over_cost < 0 or self.exec_target < 1:
            raise ConfigError(f"residual training: over_cost must be >= 0 and exec_target >= 1, "
                              f"got {self.over_cost} and {self.exec_target}")
        if not self.sigma0 > 0:
            raise ConfigError(f"residual training: sigma0 must be > 0, got {self.sigma0}")
        unknown = [h for h in self.heads if h not in HEADS]
        if not self.heads or unknown:
            raise ConfigError(f"residual training: heads must be some of {list(HEADS)}, got "
                              f"{list(self.heads)}")
        if self.base != "ilc" and not str(self.base).endswith(".zip"):
            raise ConfigError(f"residual training: base must be 'ilc' or a model .zip, got "
                              f"{self.base!r}")


def _variants(cfg: ResidualTrainConfig, env_kwargs: dict[str, Any]) -> list[dict[str, Any]]:
    return [dict(env_kwargs, **v) for v in cfg.variants] or [dict(env_kwargs)]


def _init(env_id: str, variants: list[dict[str, Any]], base: str, heads: tuple[str, ...]
          ) -> None:
    import gymnasium as gym

    import robodraw_env  # noqa: F401
    from agents.learned.residual import ResidualILCPolicy

    _WORKER.clear()
    envs = [gym.make(env_id, **kw).unwrapped for kw in variants]
    _WORKER["envs"] = envs
    _WORKER["heads"] = heads
    # one policy per env, its weights set per episode (a saved base loads once)
    _WORKER["pols"] = [ResidualILCPolicy.for_env(e, None, base=base, heads=heads) for e in envs]


def _episode(args: tuple[np.ndarray | None, int, int]) -> dict[str, Any]:
    """One episode of the base alone (``theta`` None) or with the residual ``theta``, on
    ``seed`` in env variant ``v``."""
    from agents.learned.residual import split_weights

    theta, seed, v = args
    env = _WORKER["envs"][v]
    pol = _WORKER["pols"][v]
    pol.weights = split_weights(np.zeros(n_weights(_WORKER["heads"])) if theta is None
                                else theta, _WORKER["heads"])
    pol.reset()
    obs, info = env.reset(seed=seed)
    term, trunc = bool(info.get("terminated")), bool(info.get("truncated"))
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol.predict(obs))
    return {"seed": seed, "variant": v, "success": bool(term),
            "executions": int(info["executions"]), "f1": float(info["f1"])}


def episode_cost(row: dict[str, Any], budget: int, cfg: ResidualTrainConfig) -> float:
    """Executions to acceptance (a failure: the budget + ``fail_cost``), each past
    ``exec_target`` ``over_cost`` more, minus the F1 weight."""
    execs = row["executions"] if row["success"] else budget + cfg.fail_cost
    over = max(float(execs) - cfg.exec_target, 0.0)
    return float(execs + cfg.over_cost * over - cfg.f1_weight * row["f1"])


class _Runner:
    """Episodes in this process or in ``workers`` processes, each keeping its env."""

    def __init__(self, cfg: ResidualTrainConfig, env_kwargs: dict[str, Any]) -> None:
        args = (cfg.env_id, _variants(cfg, env_kwargs), cfg.base, tuple(cfg.heads))
        self.pool = (ProcessPoolExecutor(cfg.workers, initializer=_init, initargs=args)
                     if cfg.workers > 1 else None)
        if self.pool is None:
            _init(*args)

    def run(self, tasks: list[tuple[np.ndarray | None, int, int]]) -> list[dict[str, Any]]:
        if self.pool is None:
            return [_episode(t) for t in tasks]
        return list(self.pool.map(_episode, tasks))

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r["executions"] for r in rows if r["success"]]
    return {"episodes": len(rows), "success": round(float(np.mean([r["success"] for r in rows])), 4),
            "median_executions": float(np.median(ok)) if ok else None,
            "mean_executions": round(float(np.mean([r["executions"] for r in rows])), 3),
            "mean_f1": round(float(np.mean([r["f1"] for r in rows])), 4)}


def _resumed(resume: str | Path | None, heads: tuple[str, ...]
             ) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """(the start weights of ``heads``, the earlier stages' records): zeros (= the base) and
    none, or a model file's weights (zeros for a head it lacks) and its record with the
    stages before it."""
    if resume is None:
        return np.zeros(n_weights(heads)), []
    p = Path(resume)
    if not p.is_file():
        raise ConfigError(f"--resume {p}: no such residual model file")
    try:
        data = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"--resume {p}: cannot read a residual model ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"--resume {p}: not a residual model (a JSON object)")
    try:
        read = read_heads(data, f"--resume {p}")
    except InputError as exc:
        raise ConfigError(str(exc)) from None
    # a head the file lacks starts at zero: it does not act, so the fit starts from exactly
    # the policy the file gives (a new head added to a fitted residual)
    parts = [read[h] if h in read else np.zeros(len(HEADS[h][0])) for h in heads]
    theta = np.concatenate(parts)
    prev = {k: v for k, v in data.items() if k not in ("heads", "kind", "stages")}
    return theta, [*data.get("stages", []), {**prev, "model": str(p)}]


def checkpoint_path(out: str | Path) -> Path:
    """Where a fit writing ``out`` keeps its state after every generation."""
    return Path(str(out) + ".partial.pkl")


def _load_checkpoint(path: Path, cfg: ResidualTrainConfig, resume: str | Path | None
                     ) -> dict[str, Any] | None:
    """The state an interrupted fit left (None: none), refused when it is another fit's."""
    if not path.is_file():
        return None
    try:
        state = pickle.loads(path.read_bytes())
    except Exception as exc:  # noqa: BLE001 - any unreadable state is the same error
        raise ConfigError(f"{path}: an interrupted fit's state that cannot be read ({exc}); "
                          "delete it to start afresh") from None
    want = {"config": asdict(cfg), "resume": None if resume is None else str(resume)}
    got = {k: state.get(k) for k in want}
    if got != want:
        diff = sorted(k for k in want["config"] if (got["config"] or {}).get(k) != want["config"][k])
        raise ConfigError(f"{path}: an interrupted fit of other settings (differs in "
                          f"{diff or ['resume']}); delete it or write to another --out")
    return state


def _save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Written whole or not at all (a kill mid-write leaves the previous generation's)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(pickle.dumps(state))
    os.replace(tmp, path)


def train_residual(cfg: ResidualTrainConfig, out: str | Path, command: str | None = None,
                   log: Any = None, resume: str | Path | None = None) -> Path:
    """CMA-ES over the residual's weights from zero (= its base), or from the weights of the
    model ``resume`` (its record joins ``stages``); writes ``out`` (the model file).

    After every generation the whole search state (CMA-ES, the episode generator, the curve,
    the base's episodes) is kept in :func:`checkpoint_path` ``(out)``: run the same command
    again after an interruption and the fit goes on from the last finished generation, to
    the weights an uninterrupted run gives; the file is removed when ``out`` is written."""
    import cma
    import gymnasium as gym

    import robodraw_env  # noqa: F401
    from robodraw_core.records import machine as machine_info

    t0 = time.perf_counter()
    probe = gym.make(cfg.env_id, **cfg.env_kwargs)
    budget = int(probe.unwrapped.config.max_iterations)
    probe.close()
    rng = np.random.default_rng(cfg.seed)
    heads = tuple(cfg.heads)
    x0, stages = _resumed(resume, heads)
    n_var = len(_variants(cfg, cfg.env_kwargs))
    try:  # CMA-ES searches these; the rest stay where the fit starts (0, or the resumed file's)
        free = free_mask(heads, cfg.fixed_point, tuple(cfg.features))
    except InputError as exc:
        raise ConfigError(f"residual training: {exc}") from None

    def full(x: Any) -> np.ndarray:
        out = np.array(x0, float)
        out[free] = np.asarray(x, float)
        return out

    es = cma.CMAEvolutionStrategy(x0[free], cfg.sigma0,
                                  {"popsize": cfg.popsize, "seed": cfg.seed + 1, "verbose": -9})
    curve: list[dict[str, Any]] = []
    ilc_cache: dict[int, dict[str, Any]] = {}
    ckpt = checkpoint_path(out)
    state = _load_checkpoint(ckpt, cfg, resume)
    first, before = 0, 0.0
    if state is not None:
        es, curve, ilc_cache = state["es"], state["curve"], state["base_episodes"]
        rng.bit_generator.state = state["rng"]
        # cma samples its candidates from numpy's global generator (seeded by its "seed")
        np.random.set_state(state["cma_rng"])
        first, before = len(curve), float(state["wall_s"])
        t0 -= before
        if log is not None:
            log(f"{ckpt}: going on from generation {first} ({before:.0f} s run before)")
    runner = _Runner(cfg, cfg.env_kwargs)
    try:
        for gen in range(first, cfg.generations):
            seeds = [int(s) for s in rng.integers(0, 2**31 - 1, cfg.episodes)]
            found = es.ask()
            cands = [full(c) for c in found]
            new = [s for s in seeds if s not in ilc_cache]
            var = {s: k % n_var for k, s in enumerate(seeds)}
            tasks: list[tuple[np.ndarray | None, int, int]] = [(None, s, var[s]) for s in new]
            tasks += [(np.asarray(c), s, var[s]) for c in cands for s in seeds]
            rows = runner.run(tasks)
            for r in rows[: len(new)]:
                ilc_cache[r["seed"]] = r
            rows = rows[len(new):]
            costs = []
            for i in range(len(cands)):
                part = rows[i * len(seeds):(i + 1) * len(seeds)]
                costs.append(float(np.mean([episode_cost(r, budget, cfg) for r in part])))
            es.tell(found, costs)
            base = [ilc_cache[s] for s in seeds]
            entry = {"generation": gen, "seeds": seeds,
                     # the base alone (ILC, or the saved model the residual corrects); the
                     # first models' records call these "ilc_cost" and "ilc"
                     "base_cost": round(float(np.mean([episode_cost(r, budget, cfg) for r in base])), 4),
                     "best_cost": round(min(costs), 4), "median_cost": round(float(np.median(costs)), 4),
                     "base": _summary(base), "sigma": round(float(es.sigma), 4),
                     "mean": [round(float(v), 4) for v in full(es.mean)],
                     "wall_s": round(time.perf_counter() - t0, 1)}
            curve.append(entry)
            _save_checkpoint(ckpt, {"config": asdict(cfg), "resume": None if resume is None
                                    else str(resume), "es": es, "rng": rng.bit_generator.state,
                                    "cma_rng": np.random.get_state(),
                                    "curve": curve, "base_episodes": ilc_cache,
                                    "wall_s": time.perf_counter() - t0})
            if log is not None:
                log(f"gen {gen}: base {entry['base_cost']:.3f}, best {entry['best_cost']:.3f}, "
                    f"median {entry['median_cost']:.3f}, sigma {entry['sigma']:.3f} "
                    f"({entry['wall_s']:.0f} s)")
    finally:
        runner.close()
    theta = full(es.mean)
    # the fitted mean against its base on the val split (the same seeds for both)
    val_seeds = list(range(cfg.val_seed, cfg.val_seed + cfg.val_episodes))
    runner = _Runner(cfg, cfg.val_env_kwargs)
    try:
        n_val = len(_variants(cfg, cfg.val_env_kwargs))
        rows = runner.run([(None, s, k % n_val) for k, s in enumerate(val_seeds)]
                          + [(theta, s, k % n_val) for k, s in enumerate(val_seeds)])
    finally:
        runner.close()
    val = {"seeds": [val_seeds[0], val_seeds[-1]], "env_kwargs": cfg.val_env_kwargs,
           "base": _summary(rows[: len(val_seeds)]), "residual": _summary(rows[len(val_seeds):])}
    algo = "CMA-ES (residual on ILC)" if cfg.base == "ilc" else f"CMA-ES (residual on {cfg.base})"
    record = {"algo": algo, "env_id": cfg.env_id, "config": asdict(cfg),
              "command": command, "wall_s": round(time.perf_counter() - t0, 1),
              "machine": machine_info(), "episodes_run": len(ilc_cache) + cfg.generations
              * cfg.popsize * cfg.episodes, "resumed_from": None if resume is None else str(resume),
              "curve": curve, "validation": val, "stages": stages}
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(to_json(theta, record, heads, cfg.base), indent=1))
    ckpt.unlink(missing_ok=True)
    return path
