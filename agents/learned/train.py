"""Training correction policies with Stable-Baselines3 (hyper-parameters keyed by env id)."""

from __future__ import annotations

import ast
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robodraw_core.configio import load_yaml
from robodraw_core.errors import ConfigError, MissingExtraError

ALGOS = ("PPO", "SAC", "TD3", "A2C")
_ALLOWED = {"policy", "n_envs", "obs_keys", "env_kwargs", "n_timesteps", "policy_kwargs", "learning_rate", "n_steps",
            "bc_episodes", "bc_epochs", "eval_env_kwargs", "eval_freq", "eval_episodes", "checkpoint_freq",
            "batch_size", "n_epochs", "gamma", "gae_lambda", "ent_coef", "clip_range", "vf_coef",
            "max_grad_norm", "buffer_size", "learning_starts", "tau", "train_freq", "gradient_steps"}


def load_hyperparams(path: str | Path, env_id: str) -> dict[str, Any]:
    """The section for ``env_id`` of an rl-zoo style YAML, checked for unknown keys."""
    data = load_yaml(path)
    if env_id not in data:
        raise ConfigError(f"{path}: no hyper-parameters for {env_id!r}; sections: {sorted(data)}")
    hp = dict(data[env_id])
    unknown = sorted(set(hp) - _ALLOWED)
    if unknown:
        raise ConfigError(f"{path}: {env_id}: unknown key(s) {unknown}; allowed: {sorted(_ALLOWED)}")
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = _parse_kwargs(hp["policy_kwargs"], f"{path}: {env_id}.policy_kwargs")
    return hp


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


def _keep_keys(env: Any, keys: list[str]) -> Any:
    """Observation filter: a policy may see only some keys (e.g. without the image)."""
    from gymnasium.wrappers import FilterObservation

    return FilterObservation(env, keys)


POLICIES = {"SlotPolicy": "agents.learned.network:SlotActorCriticPolicy"}


def _policy_class(name: str) -> Any:
    """SB3's policy names pass through; ``SlotPolicy`` is the project's slot-equivariant net."""
    if name in POLICIES:
        import importlib

        mod, cls = POLICIES[name].split(":")
        return getattr(importlib.import_module(mod), cls)
    return name


@dataclass(frozen=True)
class TrainSettings:
    """The project's own keys of a hyper-parameter block (the rest go to the SB3 algorithm)."""

    n_envs: int
    n_timesteps: int
    policy: Any
    obs_keys: list[str] | None
    env_kwargs: dict[str, Any]
    bc_episodes: int
    bc_epochs: int
    eval_env_kwargs: dict[str, Any]
    eval_freq: int
    eval_episodes: int
    checkpoint_freq: int

    @classmethod
    def pop_from(cls, hp: dict[str, Any], timesteps: int | None,
                 env_kwargs: dict[str, Any] | None) -> TrainSettings:
        """Take the project's keys out of ``hp`` (in place), leaving the algorithm's."""
        n_envs = int(hp.pop("n_envs", 1))
        n_timesteps = int(timesteps if timesteps is not None else hp.pop("n_timesteps", 10000))
        hp.pop("n_timesteps", None)
        return cls(
            n_envs=n_envs, n_timesteps=n_timesteps,
            policy=_policy_class(hp.pop("policy", "MultiInputPolicy")),
            obs_keys=list(hp.pop("obs_keys", [])) or None,
            env_kwargs={**dict(hp.pop("env_kwargs", {}) or {}), **(env_kwargs or {})},
            bc_episodes=int(hp.pop("bc_episodes", 0)),
            bc_epochs=int(hp.pop("bc_epochs", 20)),
            eval_env_kwargs=dict(hp.pop("eval_env_kwargs", {}) or {}),
            eval_freq=int(hp.pop("eval_freq", 0)),
            eval_episodes=int(hp.pop("eval_episodes", 20)),
            checkpoint_freq=int(hp.pop("checkpoint_freq", 0)),
        )

    def wrapper(self) -> dict[str, Any]:
        """``make_vec_env`` keywords that keep only ``obs_keys`` of the observation."""
        return {"wrapper_class": _keep_keys if self.obs_keys else None,
                "wrapper_kwargs": {"keys": self.obs_keys} if self.obs_keys else None}


def _tensorboard_dir(out: Path) -> str | None:
    """SB3's convention: TensorBoard event files under OUT/tb/<ALGO>_1 (``robodraw report``
    links them); None without tensorboard."""
    try:
        import tensorboard  # noqa: F401
    except ModuleNotFoundError:
        return None
    return str(out / "tb")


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
        from stable_baselines3.common.env_util import make_vec_env

        eval_env = make_vec_env(env_id, n_envs=1, seed=seed + 10_000,
                                env_kwargs={**st.env_kwargs, **st.eval_env_kwargs}, **st.wrapper())
        callbacks.append(EvalCallback(eval_env, n_eval_episodes=st.eval_episodes,
                                      eval_freq=max(1, st.eval_freq // st.n_envs),
                                      best_model_save_path=str(out), log_path=str(out / "eval"),
                                      deterministic=True, verbose=0))
    return callbacks


def train(env_id: str, out_dir: str | Path, hyperparams: str | Path, algo: str = "PPO",
          timesteps: int | None = None, seed: int = 0, env_kwargs: dict[str, Any] | None = None,
          vec: str = "dummy", resume: str | Path | None = None, progress: bool = False) -> Path:
    """Train ``algo`` on ``env_id``; writes ``model.zip`` and ``model.json`` into ``out_dir``.

    With ``eval_freq`` in the hyper-parameters an ``EvalCallback`` scores the policy on the
    validation split (``eval_env_kwargs``) and keeps ``best_model.zip``; ``checkpoint_freq``
    writes ``checkpoints/``; ``resume`` continues from a checkpoint's weights and step count.
    """
    try:
        import stable_baselines3 as sb3
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
    except ModuleNotFoundError:
        raise MissingExtraError("stable_baselines3", "rl") from None
    import robodraw_env  # noqa: F401  (registers the ids)

    algo = algo.upper()
    if algo not in ALGOS:
        raise ConfigError(f"--algo: expected one of {list(ALGOS)}, got {algo!r}")
    hp = load_hyperparams(hyperparams, env_id)
    st = TrainSettings.pop_from(hp, timesteps, env_kwargs)
    # "module:id" makes a SubprocVecEnv's child import robodraw_env (which registers the ids)
    make_id = env_id if ":" in env_id or not env_id.startswith("robodraw/") else f"robodraw_env:{env_id}"
    venv = make_vec_env(make_id, n_envs=st.n_envs, seed=seed, env_kwargs=st.env_kwargs,
                        vec_env_cls=SubprocVecEnv if vec == "subproc" else DummyVecEnv,
                        **st.wrapper())
    out = Path(out_dir)
    tb_log = _tensorboard_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    bc_info: dict[str, Any] = {}
    if resume is not None:
        from agents.learned.sb3_policy import moved_classes

        model = getattr(sb3, algo).load(str(resume), env=venv, device="cpu",
                                        tensorboard_log=tb_log,
                                        custom_objects=moved_classes(Path(resume)))
    else:
        model = getattr(sb3, algo)(st.policy, venv, seed=seed, verbose=0, device="cpu",
                                   tensorboard_log=tb_log, **hp)
        if st.bc_episodes:
            from agents.learned.behaviour_cloning import behaviour_clone

            bc_info = behaviour_clone(model, env_id, st.env_kwargs, st.bc_episodes, st.bc_epochs,
                                      seed, st.obs_keys)
    callbacks = _callbacks(st, env_id, seed, out)
    remaining = st.n_timesteps - (model.num_timesteps if resume is not None else 0)
    model.learn(total_timesteps=max(remaining, 0), callback=callbacks or None,
                reset_num_timesteps=resume is None, progress_bar=progress)
    path = out / "model.zip"
    model.save(str(path))
    wall = time.perf_counter() - t0
    (out / "model.json").write_text(json.dumps({
        "algo": algo, "env_id": env_id, "timesteps": st.n_timesteps, "seed": seed,
        "hyperparams": str(hyperparams), "obs_keys": st.obs_keys, "env_kwargs": st.env_kwargs,
        "tensorboard_log": "tb" if tb_log else None, "wall_s": round(wall, 1),
        "resumed_from": None if resume is None else str(resume), **bc_info}, indent=1))
    venv.close()
    return path
