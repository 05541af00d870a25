"""Training correction policies with Stable-Baselines3 (hyper-parameters keyed by env id)."""

from __future__ import annotations

import ast
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.learned.sb3_policy import ALGOS, algorithm_class  # noqa: F401 (ALGOS: re-exported)
from robodraw_core.configio import load_yaml
from robodraw_core.errors import ConfigError
from robodraw_core.records import machine as machine_info

#: keys of an env's section that rl-baselines3-zoo itself takes out before it passes the
#: rest to the algorithm (``ExperimentManager._preprocess_hyperparams``)
ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "policy_kwargs", "normalize", "env_wrapper",
            "vec_env_wrapper", "callback", "frame_stack", "monitor_kwargs", "noise_type",
            "noise_std", "replay_buffer_class", "replay_buffer_kwargs"}
#: the top-level section with ``robodraw train``'s own keys, per env id (the zoo reads only
#: the env id's own section and ignores it)
PROJECT_SECTION = "robodraw"
PROJECT_KEYS = {"env_kwargs", "eval_env_kwargs", "eval_freq", "eval_episodes",
                "checkpoint_freq", "bc_episodes", "bc_epochs", "canvas_mix", "obs_scale"}
#: short names ``robodraw train`` also accepts for ``policy`` (the files spell the class out,
#: as the zoo needs)
POLICIES = {"SlotPolicy": "agents.learned.network.SlotActorCriticPolicy"}


def load_hyperparams(path: str | Path, env_id: str, algo: str = "PPO"
                     ) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the zoo section for ``env_id``, ``robodraw train``'s own keys for it).

    The env id's section is rl-baselines3-zoo's format (``python -m rl_zoo3.train -conf``):
    the zoo's keys (:data:`ZOO_KEYS`) and keyword arguments of the algorithm, checked against
    its signature. Project-only keys live under the top-level ``robodraw:`` section.
    """
    import inspect

    data = load_yaml(path)
    if env_id not in data:
        raise ConfigError(f"{path}: no hyper-parameters for {env_id!r}; sections: "
                          f"{sorted(k for k in data if k != PROJECT_SECTION)}")
    hp = dict(data[env_id] or {})
    cls = algorithm_class(algo)
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "env", "policy"}
    misplaced = sorted(set(hp) & PROJECT_KEYS)
    if misplaced:
        raise ConfigError(f"{path}: {env_id}: {misplaced} are robodraw train's own keys, not the "
                          f"zoo's: put them under '{PROJECT_SECTION}: {{{env_id}: ...}}'")
    unknown = sorted(set(hp) - ZOO_KEYS - accepted)
    if unknown:
        raise ConfigError(f"{path}: {env_id}: unknown key(s) {unknown} for {cls.__name__}; "
                          f"allowed: the zoo's {sorted(ZOO_KEYS)} and {cls.__name__}'s "
                          f"{sorted(accepted)}")
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = _parse_kwargs(hp["policy_kwargs"], f"{path}: {env_id}.policy_kwargs")
    section = data.get(PROJECT_SECTION) or {}
    if not isinstance(section, dict):
        raise ConfigError(f"{path}: '{PROJECT_SECTION}' must map env ids to settings")
    project = dict(section.get(env_id) or {})
    unknown = sorted(set(project) - PROJECT_KEYS)
    if unknown:
        raise ConfigError(f"{path}: {PROJECT_SECTION}.{env_id}: unknown key(s) {unknown}; "
                          f"allowed: {sorted(PROJECT_KEYS)}")
    return hp, project


def _parse_kwargs(text: str, where: str) -> dict[str, Any]:
    """Parse ``dict(a=1, b=dict(...))`` safely (no eval)."""
    try:
        node = ast.parse(text, mode="eval").body
    except SyntaxError as exc:
        raise ConfigError(f"{where}: not a dict(...) expression: {exc}") from None

    def conv(n: ast.AST) -> Any:
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "dict":
            return {kw.arg: conv(kw.value) for kw in n.keywords}
        return ast.literal_eval(n)

    try:
        out = conv(node)
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if not isinstance(out, dict):
        raise ConfigError(f"{where}: expected dict(...), got {type(out).__name__}")
    return out


def class_by_name(name: str, where: str) -> Any:
    """``package.module.Class`` → the class (as the zoo's ``get_class_by_name``)."""
    import importlib

    name = POLICIES.get(name, name)
    mod, _, cls = name.rpartition(".")
    try:
        return getattr(importlib.import_module(mod), cls)
    except (ImportError, AttributeError, ValueError) as exc:
        raise ConfigError(f"{where}: cannot import {name!r} ({exc})") from None


def _policy_class(name: str) -> Any:
    """SB3's names (``MultiInputPolicy``) pass through; a dotted path is imported."""
    if name in POLICIES or "." in name:
        return class_by_name(name, "policy")
    return name


def env_wrappers(spec: Any, where: str = "env_wrapper") -> list[tuple[Any, dict[str, Any]]]:
    """The zoo's ``env_wrapper``: ``module.Class``, ``{module.Class: kwargs}`` or a list."""
    if spec is None:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out: list[tuple[Any, dict[str, Any]]] = []
    for item in items:
        if isinstance(item, str):
            out.append((class_by_name(item, where), {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, kw), = item.items()
            out.append((class_by_name(str(name), where), dict(kw or {})))
        else:
            raise ConfigError(f"{where}: expected 'module.Class' or {{module.Class: kwargs}}, "
                              f"got {item!r}")
    return out


class _Wrapped:
    """``make_vec_env``'s ``wrapper_class``: the zoo's wrappers in order (picklable)."""

    def __init__(self, wrappers: list[tuple[Any, dict[str, Any]]]) -> None:
        self.wrappers = wrappers

    def __call__(self, env: Any) -> Any:
        for cls, kw in self.wrappers:
            env = cls(env, **kw)
        return env


@dataclass(frozen=True)
class TrainSettings:
    """What ``robodraw train`` does besides the algorithm: envs, warm start, evaluation."""

    n_envs: int
    n_timesteps: int
    policy: Any
    wrappers: list[tuple[Any, dict[str, Any]]]
    env_kwargs: dict[str, Any]
    bc_episodes: int
    bc_epochs: int
    eval_env_kwargs: dict[str, Any]
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int
    canvas_mix: list[dict[str, Any]]
    obs_scale: dict[str, Any]

    @classmethod
    def pop_from(cls, hp: dict[str, Any], project: dict[str, Any], timesteps: int | None,
                 env_kwargs: dict[str, Any] | None) -> TrainSettings:
        """Take the zoo's own keys out of ``hp`` (in place), leaving the algorithm's."""
        n_envs = int(hp.pop("n_envs", 1))
        n_timesteps = int(timesteps if timesteps is not None else hp.pop("n_timesteps", 10000))
        hp.pop("n_timesteps", None)
        for key in ("normalize", "vec_env_wrapper", "callback", "frame_stack", "monitor_kwargs"):
            if key in hp:
                raise ConfigError(f"{key}: a zoo option robodraw train does not support; train "
                                  "with rl_zoo3 itself for it")
        mix = [dict(v) for v in project.get("canvas_mix") or []]
        wrappers = env_wrappers(hp.pop("env_wrapper", None))
        obs_scale = dict(project.get("obs_scale") or {})
        if mix:  # the mixture sees each canvas through ScaleFreeObservation itself
            for c, kw in wrappers:
                if c.__name__ == "ScaleFreeObservation":
                    obs_scale = {**kw, **obs_scale}
            wrappers = [(c, kw) for c, kw in wrappers if c.__name__ != "ScaleFreeObservation"]
        return cls(
            n_envs=n_envs, n_timesteps=n_timesteps,
            policy=_policy_class(hp.pop("policy", "MultiInputPolicy")),
            wrappers=wrappers,
            env_kwargs={**dict(project.get("env_kwargs") or {}), **(env_kwargs or {})},
            bc_episodes=int(project.get("bc_episodes", 0)),
            bc_epochs=int(project.get("bc_epochs", 20)),
            eval_env_kwargs=dict(project.get("eval_env_kwargs") or {}),
            eval_freq=int(project.get("eval_freq", 0)),
            eval_episodes=int(project.get("eval_episodes", 20)),
            checkpoint_freq=int(project.get("checkpoint_freq", 0)),
            canvas_mix=mix,
            obs_scale=obs_scale,
        )

    def obs_keys(self) -> list[str] | None:
        """The keys a ``FilterObservation`` wrapper keeps (None: all)."""
        for cls, kw in self.wrappers:
            if cls.__name__ == "FilterObservation":
                return list(kw.get("filter_keys", []))
        return None

    def scale(self) -> dict[str, Any] | None:
        """The ``ScaleFreeObservation`` the model sees the env through, if any."""
        for cls, kw in self.wrappers:
            if cls.__name__ == "ScaleFreeObservation":
                return kw
        if self.canvas_mix:
            return self.obs_scale
        return None

    def env_factory(self, env_id: str, extra: dict[str, Any] | None = None) -> Any:
        """``make_vec_env``'s env: the id, or a :class:`CanvasMixture` over ``canvas_mix``."""
        kwargs = {**self.env_kwargs, **(extra or {})}
        if not self.canvas_mix:
            return env_id, kwargs
        from functools import partial

        from agents.learned.scale import CanvasMixture

        mm = float(self.obs_scale.get("mm_per_obs_px", 0.9))
        return partial(CanvasMixture, env_id, self.canvas_mix, mm, **kwargs), {}

    def wrapper(self) -> dict[str, Any]:
        return {"wrapper_class": _Wrapped(self.wrappers) if self.wrappers else None}

    def scale_record(self, env_id: str) -> dict[str, Any] | None:
        """The :class:`ObsScale` the model was trained at, as recorded with it."""
        if self.canvas_mix:
            from agents.learned.scale import mixture_scale

            mm = float(self.obs_scale.get("mm_per_obs_px", 0.9))
            return mixture_scale(env_id, self.canvas_mix, mm, self.env_kwargs).to_dict()
        kw = self.scale()
        if kw is None:
            return None
        from agents.learned.scale import ObsScale

        return ObsScale.from_dict(kw).to_dict()


def _tensorboard_dir(out: Path) -> str | None:
    """SB3's convention: TensorBoard event files under OUT/tb/<ALGO>_1 (``robodraw report``
    links them); None without tensorboard."""
    try:
        import tensorboard  # noqa: F401
    except ModuleNotFoundError:
        return None
    return str(out / "tb")


def make_env(st: TrainSettings, env_id: str, extra: dict[str, Any] | None = None) -> Any:
    """One training env as ``make_vec_env`` builds it (without its Monitor)."""
    import gymnasium as gym

    import robodraw_env  # noqa: F401

    factory, kwargs = st.env_factory(_make_id(env_id), extra)
    env = gym.make(factory, **kwargs) if isinstance(factory, str) else factory()
    return st.wrapper()["wrapper_class"](env) if st.wrappers else env


def _make_id(env_id: str) -> str:
    """"module:id" makes a SubprocVecEnv's child import robodraw_env (which registers them)."""
    return env_id if ":" in env_id or not env_id.startswith("robodraw/") else f"robodraw_env:{env_id}"


def _vec(st: TrainSettings, env_id: str, n_envs: int, seed: int, extra: dict[str, Any] | None,
         subproc: bool) -> Any:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    factory, kwargs = st.env_factory(_make_id(env_id), extra)
    return make_vec_env(factory, n_envs=n_envs, seed=seed, env_kwargs=kwargs,
                        vec_env_cls=SubprocVecEnv if subproc else DummyVecEnv, **st.wrapper())


def _callbacks(st: TrainSettings, env_id: str, seed: int, out: Path) -> list[Any]:
    """Checkpoints every ``checkpoint_freq`` steps; validation-split evaluation every
    ``eval_freq`` steps, keeping ``best_model.zip``."""
    callbacks: list[Any] = []
    if st.checkpoint_freq:
        from stable_baselines3.common.callbacks import CheckpointCallback

        callbacks.append(CheckpointCallback(max(1, st.checkpoint_freq // st.n_envs),
                                            str(out / "checkpoints"), name_prefix="model"))
    if st.eval_freq:
        from stable_baselines3.common.callbacks import EvalCallback

        eval_env = _vec(st, env_id, 1, seed + 10_000, st.eval_env_kwargs, subproc=False)
        callbacks.append(EvalCallback(eval_env, n_eval_episodes=st.eval_episodes,
                                      eval_freq=max(1, st.eval_freq // st.n_envs),
                                      best_model_save_path=str(out), log_path=str(out / "eval"),
                                      deterministic=True, verbose=0))
    return callbacks


#: the keys of a training record (model.json), all written by :func:`train`
RECORD_KEYS = ("algo", "env_id", "timesteps", "seed", "hyperparams", "command", "obs_keys",
               "obs_scale", "canvas_mix", "env_kwargs", "tensorboard_log", "wall_s", "machine",
               "resumed_from", "bc_samples", "bc_final_mse", "validation", "stages", "shipped")


def _record_of(model_path: Path) -> dict[str, Any] | None:
    """The training record beside a model (its ``model.json``; a ``best_model.zip`` shares
    its run's), or None."""
    for cand in (model_path.with_suffix(".json"), model_path.parent / "model.json"):
        if cand.is_file():
            try:
                return dict(json.loads(cand.read_text()))
            except (json.JSONDecodeError, TypeError, ValueError):
                raise ConfigError(f"{cand}: malformed training record") from None
    return None


def _evaluations(out: Path) -> dict[str, Any] | None:
    """The validation curve EvalCallback wrote (``eval/evaluations.npz``)."""
    f = out / "eval" / "evaluations.npz"
    if not f.is_file():
        return None
    import numpy as np

    d = np.load(f)
    ret = d["results"].mean(axis=1)
    steps = d["ep_lengths"].mean(axis=1)
    best = int(np.argmax(ret))
    return {"timesteps": [int(t) for t in d["timesteps"]],
            "val_mean_return": [round(float(r), 4) for r in ret],
            "val_mean_executions": [round(float(x), 3) for x in steps],
            "best_at": int(d["timesteps"][best]), "best_val_mean_return": round(float(ret[best]), 4)}


def _warm_start(cls: Any, resume: Path, st: TrainSettings, venv: Any, seed: int,
                tb_log: str | None, hp: dict[str, Any], custom: dict[str, Any]) -> Any:
    """A new model for ``venv``'s spaces with the weights and step count of ``resume``: a
    slot network trained on other slot counts or picture sizes (nothing in its weights
    depends on them). Its optimizer starts afresh."""
    from agents.learned.network import SlotActorCriticPolicy

    old = cls.load(str(resume), device="cpu", custom_objects=custom)
    if not isinstance(old.policy, SlotActorCriticPolicy):
        raise ConfigError(f"--resume {resume}: trained for other spaces, and not a slot network "
                          "whose weights fit any slot count or picture size")
    model = cls(st.policy, venv, seed=seed, verbose=0, device="cpu", tensorboard_log=tb_log, **hp)
    model.policy.load_state_dict(old.policy.state_dict())
    model.num_timesteps = old.num_timesteps
    return model


def train(env_id: str, out_dir: str | Path, hyperparams: str | Path, algo: str = "PPO",
          timesteps: int | None = None, seed: int = 0, env_kwargs: dict[str, Any] | None = None,
          vec: str = "dummy", resume: str | Path | None = None, progress: bool = False,
          command: str | None = None) -> Path:
    """Train ``algo`` on ``env_id``; writes ``model.zip`` and ``model.json`` into ``out_dir``.

    With ``eval_freq`` an ``EvalCallback`` scores the policy on the validation split
    (``eval_env_kwargs``) and keeps ``best_model.zip``; ``checkpoint_freq`` writes
    ``checkpoints/``; ``resume`` continues from a model's weights and step count, with
    ``seed`` (not the one saved in the zip: SB3 would reseed from it). ``model.json`` is the
    whole record: settings, seed, machine, wall time, validation curve, and the records of
    the stages it was resumed from (``stages``).
    """
    import robodraw_env  # noqa: F401  (registers the ids)

    cls = algorithm_class(algo)
    algo = algo.upper()
    hp, project = load_hyperparams(hyperparams, env_id, algo)
    st = TrainSettings.pop_from(hp, project, timesteps, env_kwargs)
    venv = _vec(st, env_id, st.n_envs, seed, None, subproc=vec == "subproc")
    out = Path(out_dir)
    tb_log = _tensorboard_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    machine = machine_info()
    t0 = time.perf_counter()
    bc_info: dict[str, Any] = {}
    stages: list[dict[str, Any]] = []
    if resume is not None:
        from agents.learned.sb3_policy import moved_classes

        custom = moved_classes(Path(resume))
        try:
            model = cls.load(str(resume), env=venv, device="cpu", tensorboard_log=tb_log,
                             custom_objects=custom)
        except ValueError as exc:  # other spaces: a slot network's weights still fit
            if "spaces do not match" not in str(exc):
                raise
            model = _warm_start(cls, Path(resume), st, venv, seed, tb_log, hp, custom)
        model.set_random_seed(seed)  # this run's seed, not the zip's
        model.seed = seed
        venv.seed(seed)
        model._last_obs = None  # noqa: SLF001 - reset the envs with this seed on learn()
        pol = model.policy
        if getattr(pol, "log_std_converted", False):  # an old per-slot log-std: fresh optimizer
            pol.optimizer = pol.optimizer_class(pol.parameters(), lr=model.lr_schedule(1),
                                                **pol.optimizer_kwargs)
        prev = _record_of(Path(resume))
        if prev is not None:  # only what train() writes (a hand-made note is not a record)
            stages = [*prev.get("stages", []),
                      {**{k: prev[k] for k in RECORD_KEYS if k in prev and k != "stages"},
                       "model": str(resume)}]
    else:
        model = cls(st.policy, venv, seed=seed, verbose=0, device="cpu", tensorboard_log=tb_log, **hp)
        if st.bc_episodes:
            from agents.learned.behaviour_cloning import behaviour_clone

            bc_info = behaviour_clone(model, lambda: make_env(st, env_id), st.bc_episodes,
                                      st.bc_epochs, seed)
    callbacks = _callbacks(st, env_id, seed, out)
    remaining = st.n_timesteps - (model.num_timesteps if resume is not None else 0)
    model.learn(total_timesteps=max(remaining, 0), callback=callbacks or None,
                reset_num_timesteps=resume is None, progress_bar=progress)
    path = out / "model.zip"
    model.save(str(path))
    wall = time.perf_counter() - t0
    record = {
        "algo": algo, "env_id": env_id, "timesteps": st.n_timesteps, "seed": seed,
        "hyperparams": str(hyperparams), "command": command, "obs_keys": st.obs_keys(),
        "obs_scale": st.scale_record(env_id), "canvas_mix": st.canvas_mix or None,
        "env_kwargs": st.env_kwargs, "tensorboard_log": "tb" if tb_log else None,
        "wall_s": round(wall, 1), "machine": machine,
        "resumed_from": None if resume is None else str(resume), **bc_info,
        "validation": _evaluations(out), "stages": stages}
    (out / "model.json").write_text(json.dumps(record, indent=1))
    if (out / "best_model.zip").is_file():
        (out / "best_model.json").write_text(json.dumps({**record, "shipped": "best"}, indent=1))
    venv.close()
    return path
