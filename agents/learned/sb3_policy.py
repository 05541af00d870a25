"""A saved Stable-Baselines3 model behind the :class:`agents.policy.Policy` protocol.

The model's spaces are checked against the env's before it acts: a model trained with other
node slots, image size or features would act on garbage.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robodraw_core.errors import InputError, MissingExtraError

#: module paths that saved models may name but that have moved (old → new); a model pickles
#: its policy class by module path, so a model trained before the move names the old one
MOVED_MODULES = {"agents.policy_net": "agents.learned.network"}


def saved_data(path: Path) -> dict[str, Any]:
    """The ``data`` JSON of an SB3 model zip (its algorithm, policy class, spaces …)."""
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as zf:
            return json.loads(zf.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, OSError) as exc:
        raise InputError(f"{path}: not a Stable-Baselines3 model zip ({exc})") from None


def moved_classes(path: Path, data: dict[str, Any] | None = None) -> dict[str, Any]:
    """SB3 ``custom_objects`` for a saved model: each saved object that names a moved module
    (:data:`MOVED_MODULES`) is unpickled with the module path mapped to its new place.

    Returns {} for a model that names no moved module (SB3 then loads it as saved), or that
    cannot be read (SB3's own load reports it). ``data``: the zip's, if already read.
    """
    import base64
    import binascii
    import io
    import pickle

    class _Remap(pickle.Unpickler):
        def find_class(self, module: str, name: str) -> Any:
            return super().find_class(MOVED_MODULES.get(module, module), name)

    if data is None:
        try:
            data = saved_data(path)
        except InputError:
            return {}
    out: dict[str, Any] = {}
    for key, value in data.items():
        if not (isinstance(value, dict) and isinstance(value.get(":serialized:"), str)):
            continue
        try:
            raw = base64.b64decode(value[":serialized:"])
        except (binascii.Error, ValueError):
            continue
        if any(old.encode() in raw for old in MOVED_MODULES):
            out[key] = _Remap(io.BytesIO(raw)).load()
    return out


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
        data = saved_data(p)
        algo_name = _algo(p, data)
        algo = getattr(sb3, algo_name, None)
        if algo is None:
            raise InputError(f"{p}: unknown algorithm {algo_name!r} in the saved model")
        try:
            self.model = algo.load(str(p), device=device, custom_objects=moved_classes(p, data))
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
    """The ``model.json`` written beside a model by ``agents.learned.train`` ({} if absent)."""
    import json

    meta = path.with_suffix(".json")
    if not meta.is_file():
        return {}
    try:
        out = json.loads(meta.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{meta}: malformed JSON: {exc}") from None
    return out if isinstance(out, dict) else {}


def _algo(path: Path, data: dict[str, Any]) -> str:
    """The algorithm's class name: ``model.json``'s, else guessed from the saved policy class
    in the zip's ``data`` (default PPO)."""
    policy_class = data.get("policy_class", {}).get(":serialized:", "")
    algo = _meta(path).get("algo")
    if algo:
        return str(algo).upper()
    return "SAC" if "sac" in policy_class.lower() else "PPO"
