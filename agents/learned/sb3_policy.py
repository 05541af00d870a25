"""A saved Stable-Baselines3 model behind the :class:`agents.policy.Policy` protocol.

The model's spaces are checked against the env's before it acts: a model trained with other
node slots, image size or features would act on garbage.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robodraw_core.errors import ConfigError, InputError, MissingExtraError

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


#: the algorithms a model may be trained or loaded with (TQC: sb3-contrib)
ALGOS = ("PPO", "SAC", "TD3", "A2C", "TQC")


def algorithm_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib: TQC) class of ``algo``."""
    algo = algo.upper()
    if algo not in ALGOS:
        raise ConfigError(f"--algo: expected one of {list(ALGOS)}, got {algo!r}")
    try:
        if algo == "TQC":
            import sb3_contrib

            return sb3_contrib.TQC
        import stable_baselines3 as sb3
    except ModuleNotFoundError as exc:
        raise MissingExtraError(exc.name or "stable_baselines3", "rl") from None
    return getattr(sb3, algo)


class SB3Policy:
    """A saved Stable-Baselines3 model behind the :class:`Policy` protocol.

    A model with the slot network (:mod:`agents.learned.network`) acts on any robodraw env
    whose node features, globals and overlap channels are its own — any canvas, any slot
    count, the faithful task included (its stroke-level part is sent as zeros): it sees the
    env through :class:`agents.learned.scale.ScaleFreeObservation` at the mm per
    observation pixel it was trained at. Any other model (an MLP) needs the exact spaces it
    was trained on; it reads only the observation keys it was trained with.
    """

    def __init__(self, path: str | Path, device: str = "cpu") -> None:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{p}: policy file not found")
        try:
            import stable_baselines3  # noqa: F401
        except ModuleNotFoundError:
            raise MissingExtraError("stable_baselines3", "rl") from None
        data = saved_data(p)
        algo_name = _algo(p, data)
        try:
            algo = algorithm_class(algo_name)
        except ConfigError:
            raise InputError(f"{p}: unknown algorithm {algo_name!r} in the saved model") from None
        try:
            self.model = algo.load(str(p), device=device, custom_objects=moved_classes(p, data))
        except Exception as exc:  # SB3 raises many kinds for a corrupt zip
            raise InputError(f"{p}: cannot load the model ({type(exc).__name__}: {exc})") from None
        self.path = p
        self.meta = _meta(p)
        space = self.model.observation_space
        self.obs_keys = list(getattr(space, "spaces", {}) or []) or None  # the model's own keys
        from agents.learned.network import SlotActorCriticPolicy

        self.slot_network = isinstance(self.model.policy, SlotActorCriticPolicy)
        self.scale = model_scale(self.meta, space, p)
        self._view: Any = None

    def check_spaces(self, env: Any) -> None:
        """Bind to ``env``, refusing one the model cannot read: for the slot network, other
        node features, globals or overlap channels; for any other model, any other shape."""
        import gymnasium as gym

        obs_space = env.observation_space
        mine = self.model.observation_space
        if not isinstance(obs_space, gym.spaces.Dict) or not isinstance(mine, gym.spaces.Dict):
            self._exact(mine, obs_space, env)
            return
        missing = [k for k in mine.spaces if k not in obs_space.spaces]
        if missing:
            raise InputError(f"{self.path}: the model reads observation key(s) {missing} that "
                             f"this env does not have (env {_describe(obs_space)})")
        theirs = gym.spaces.Dict({k: obs_space[k] for k in mine.spaces})
        if not self.slot_network:
            self._exact(mine, theirs, env)
            return
        bad = [k for k in mine.spaces if not _same_structure(k, mine[k], theirs[k])]
        if bad:
            raise InputError(
                f"{self.path}: the model reads {', '.join(bad)} with another structure: model "
                f"{_describe(mine)}, env {_describe(theirs)} (slots and image size may differ; "
                "node features, globals and overlap channels may not)")
        from agents.learned.scale import ScaleFreeObservation

        self._view = ScaleFreeObservation(env, self.scale.mm_per_obs_px, self.scale.min_obs_px, 0)

    def _exact(self, mine: Any, theirs: Any, env: Any) -> None:
        for what, a, b in (("observation", mine, theirs),
                           ("action", self.model.action_space, env.action_space)):
            if what == "action" and _is_junction_part(a, b, env):
                continue
            if not _same_space(a, b):
                raise InputError(f"{self.path}: the model was trained for a different {what} "
                                 f"space: model {_describe(a)}, env {_describe(b)} "
                                 "(same env id and j_max / obs_size / canvas as in training?)")

    def reset(self) -> None:
        return None

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        if self._view is not None:
            import torch

            seen = self._view.observation(obs)
            pol = self.model.policy
            with torch.no_grad():
                tens = {k: torch.as_tensor(np.asarray(v)[None]) for k, v in seen.items()}
                out = pol._predict(tens, deterministic=deterministic)  # noqa: SLF001
            a = np.clip(out.cpu().numpy().reshape(-1), -1.0, 1.0).astype(np.float32)
            return self._view.action(a)
        seen = {k: obs[k] for k in self.obs_keys} if self.obs_keys else obs
        action, _ = self.model.predict(seen, deterministic=deterministic)
        a = np.asarray(action, np.float32)
        if "strokes" in seen:  # the model acts on the stroke table itself
            return a
        from agents.obs import with_stroke_tail

        return with_stroke_tail(a, obs)  # zero stroke-level part where the env has one


def model_scale(meta: dict[str, Any], space: Any, path: Path) -> Any:
    """The model's :class:`ObsScale`: its record's ``obs_scale``, else the zoo's
    ``env_wrapper`` naming :class:`ScaleFreeObservation`, else its training canvas (the env
    id's ``canvas_px``) over the overlap size it was trained with."""
    from agents.learned.scale import CANVAS_MM_PER_PX, ObsScale

    if meta.get("obs_scale"):
        return ObsScale.from_dict(meta["obs_scale"])
    wrapped = _zoo_wrapper_kwargs(path)
    if wrapped is not None:
        return ObsScale.from_dict(wrapped)
    overlap = (getattr(space, "spaces", None) or {}).get("overlap")
    if overlap is None:
        return ObsScale()
    canvas = _training_canvas(meta, path)
    return ObsScale(canvas * CANVAS_MM_PER_PX / overlap.shape[-1])


def _training_canvas(meta: dict[str, Any], path: Path) -> int:
    import robodraw_env
    from robodraw_env.env_config import EnvConfig

    env_id = meta.get("env_id") or _zoo_args(path).get("env")
    kw = {**robodraw_env.ENV_VARIANTS.get(str(env_id), {}), **(meta.get("env_kwargs") or {})}
    return int(kw.get("canvas_px", EnvConfig().canvas_px))


def _zoo_dir(path: Path) -> Path | None:
    """rl-zoo3 saves ``…/<env>_<n>/<env>.zip`` and its settings in ``…/<env>_<n>/<env>/``."""
    d = path.parent / path.stem
    return d if (d / "config.yml").is_file() or (d / "args.yml").is_file() else None


def _zoo_yaml(path: Path, name: str) -> Any:
    import yaml

    d = _zoo_dir(path)
    if d is None or not (d / name).is_file():
        return None
    try:
        return yaml.load((d / name).read_text(), Loader=yaml.UnsafeLoader)  # zoo writes tuples
    except yaml.YAMLError as exc:
        raise InputError(f"{d / name}: malformed YAML: {exc}") from None


def _zoo_args(path: Path) -> dict[str, Any]:
    args = _zoo_yaml(path, "args.yml")
    return dict(args) if args else {}


def _zoo_wrapper_kwargs(path: Path) -> dict[str, Any] | None:
    """The kwargs of ``ScaleFreeObservation`` in a zoo run's ``config.yml``, if it names it."""
    cfg = _zoo_yaml(path, "config.yml")
    if not cfg:
        return None
    wrapper = dict(cfg).get("env_wrapper")
    entries = wrapper if isinstance(wrapper, list) else [wrapper]
    for e in entries:
        if isinstance(e, dict):
            for name, kw in e.items():
                if str(name).endswith("ScaleFreeObservation"):
                    return dict(kw or {})
        elif isinstance(e, str) and e.endswith("ScaleFreeObservation"):
            return {}
    return None


def _same_structure(key: str, mine: Any, theirs: Any) -> bool:
    """What the slot network needs alike: node features, globals, overlap channels."""
    a, b = tuple(getattr(mine, "shape", ())), tuple(getattr(theirs, "shape", ()))
    if key == "overlap":
        return len(a) == len(b) == 3 and a[0] == b[0]
    if key in ("nodes", "strokes"):
        return len(a) == len(b) == 2 and a[1] == b[1]
    return a == b


def _is_junction_part(model_action: Any, env_action: Any, env: Any) -> bool:
    """A junction-level action on the faithful env (its stroke part is sent as zeros)."""
    try:
        j = int(env.unwrapped.config.j_max)
    except AttributeError:
        return False
    return (getattr(model_action, "shape", None) == (1 + j,)
            and getattr(env_action, "shape", (0,))[0] > 1 + j)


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
    """The algorithm's class name: ``model.json``'s, else an rl-zoo3 run's ``args.yml``,
    else guessed from the saved policy class in the zip's ``data`` (default PPO)."""
    algo = _meta(path).get("algo") or _zoo_args(path).get("algo")
    if algo:
        return str(algo).upper()
    policy_class = str(data.get("policy_class", {}).get(":serialized:", "")).lower()
    for name in ("tqc", "sac", "td3"):
        if name in policy_class:
            return name.upper()
    return "PPO"
