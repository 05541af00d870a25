"""The common policy protocol: rule, proportional and learned policies are interchangeable."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from planners.errors import InputError, MissingExtraError


@runtime_checkable
class Policy(Protocol):
    """Maps an env observation to an action in the env's ``Box(-1, 1)`` action space."""

    def reset(self) -> None:
        """Forget per-episode memory (call at every env reset)."""

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        """The action for ``obs``."""


class SB3Policy:
    """A saved Stable-Baselines3 model behind the :class:`Policy` protocol."""

    def __init__(self, path: str | Path, device: str = "cpu") -> None:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{p}: policy file not found")
        try:
            import stable_baselines3 as sb3
        except ModuleNotFoundError:
            raise MissingExtraError("stable_baselines3", "rl") from None
        algo_name = _algo_from_zip(p)
        algo = getattr(sb3, algo_name, None)
        if algo is None:
            raise InputError(f"{p}: unknown algorithm {algo_name!r} in the saved model")
        try:
            self.model = algo.load(str(p), device=device)
        except Exception as exc:  # SB3 raises many kinds for a corrupt zip
            raise InputError(f"{p}: cannot load the model ({type(exc).__name__}: {exc})") from None
        self.path = p
        self.obs_keys = _meta(p).get("obs_keys")

    def check_spaces(self, env: Any) -> None:
        """Refuse an env whose observation or action space differs from the model's: a model
        trained with other node slots, image size or features would act on garbage."""
        import gymnasium as gym

        obs_space = env.observation_space
        if self.obs_keys and isinstance(obs_space, gym.spaces.Dict):
            obs_space = gym.spaces.Dict({k: obs_space[k] for k in self.obs_keys})
        for what, mine, theirs in (("observation", self.model.observation_space, obs_space),
                                   ("action", self.model.action_space, env.action_space)):
            if not _same_space(mine, theirs):
                raise InputError(f"{self.path}: the model was trained for a different {what} "
                                 f"space: model {_describe(mine)}, env {_describe(theirs)} "
                                 "(same env id and j_max / obs_size / canvas as in training?)")

    def reset(self) -> None:
        return None

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        if self.obs_keys:
            obs = {k: obs[k] for k in self.obs_keys}
        action, _ = self.model.predict(obs, deterministic=deterministic)
        return np.asarray(action, np.float32)


def _same_space(a: Any, b: Any) -> bool:
    import gymnasium as gym

    if isinstance(a, gym.spaces.Dict) and isinstance(b, gym.spaces.Dict):
        return set(a.spaces) == set(b.spaces) and all(_same_space(a[k], b[k]) for k in a.spaces)
    return (type(a) is type(b) and getattr(a, "shape", None) == getattr(b, "shape", None)
            and getattr(a, "dtype", None) == getattr(b, "dtype", None))


def _describe(space: Any) -> str:
    import gymnasium as gym

    if isinstance(space, gym.spaces.Dict):
        return "{" + ", ".join(f"{k}: {tuple(v.shape)}" for k, v in space.spaces.items()) + "}"
    return f"{type(space).__name__}{tuple(getattr(space, 'shape', ()) or ())}"


def _meta(path: Path) -> dict[str, Any]:
    """The ``model.json`` written beside a model by ``agents.train`` ({} if absent)."""
    import json

    meta = path.with_suffix(".json")
    if not meta.is_file():
        return {}
    try:
        out = json.loads(meta.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{meta}: malformed JSON: {exc}") from None
    return out if isinstance(out, dict) else {}


def _algo_from_zip(path: Path) -> str:
    """Read the algorithm's class name from an SB3 zip (its ``data`` JSON), default PPO."""
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: not a Stable-Baselines3 model zip ({exc})") from None
    policy_class = data.get("policy_class", {}).get(":serialized:", "")
    algo = _meta(path).get("algo")
    if algo:
        return str(algo).upper()
    return "SAC" if "sac" in policy_class.lower() else "PPO"


def make_policy(spec: str, env: Any) -> Policy:
    """``"rule"``, ``"proportional"`` or a path to a saved SB3 model, for ``env``."""
    from agents.proportional import ProportionalPolicy
    from agents.rule import RulePolicy

    if spec == "rule":
        return RulePolicy.for_env(env)
    if spec == "proportional":
        return ProportionalPolicy.for_env(env)
    if spec in ("rule-tuned", "proportional-tuned"):
        kw = tuned_settings(spec.split("-")[0], getattr(env.unwrapped.config, "z_start", "fixed"))
        cls = RulePolicy if spec.startswith("rule") else ProportionalPolicy
        return cls.for_env(env, **kw)
    if spec.endswith(".zip") or Path(spec).exists():
        pol = SB3Policy(spec)
        pol.check_spaces(env)
        return pol
    raise InputError(f"--policy: expected 'rule', 'proportional', 'rule-tuned', "
                     f"'proportional-tuned' or a model .zip, got {spec!r}")


def tuned_settings(name: str, z_start: str) -> dict[str, Any]:
    """The corrector's settings chosen on the validation split (``configs/correctors.yaml``,
    written by ``benchmarks/tune_correctors.py``) for this preliminary depth."""
    from configs import CONFIG_DIR
    from planners.configio import load_yaml

    path = CONFIG_DIR / "correctors.yaml"
    if not path.is_file():
        raise InputError(f"{path}: no tuned settings (run benchmarks/tune_correctors.py)")
    data = load_yaml(path)
    try:
        row = dict(data[name][z_start])
    except (KeyError, TypeError):
        raise InputError(f"{path}: no settings for {name!r} with z_start {z_start!r}") from None
    return {k: v for k, v in row.items() if not k.startswith("val_")}
