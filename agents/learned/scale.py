"""One learned corrector for every canvas: the env seen at a fixed physical scale.

A convolution learns line widths in observation pixels. The env resizes its overlap picture
to ``obs_size`` whatever the canvas, so the same 3 px line is 1 obs px on ``DrawTrain-v0``
(192 canvas px over 64) and 0.66 on ``Draw-v0`` (580 over 128). :class:`ScaleFreeObservation`
resamples the overlap to a fixed ``mm_per_obs_px`` instead (its size then follows the canvas),
pads it and the node table up to a minimum (so that canvases of several sizes share one
space in training) and cuts the policy's action back to the env's slots, adding zero
stroke-level corrections where the env has them. The slot network and its pooling accept
any image size and slot count, so the wrapped env of any canvas fits one model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from robodraw_core.errors import ConfigError

#: DrawTrain-v0's scale: 192 canvas px at 0.3 mm/px over 64 observation px
DEFAULT_MM_PER_OBS_PX = 0.9
#: the env's canvas scale where a drawing does not say (robodraw_env.corpus.DEFAULT_PX_PER_MM)
CANVAS_MM_PER_PX = 0.3
#: what the wrapper keeps of the env's observation; the stroke table is the faithful
#: task's and a junction-level model does not read it
KEYS = ("overlap", "nodes", "globals")


@dataclass(frozen=True)
class ObsScale:
    """How a model sees the overlap: at ``mm_per_obs_px``, padded to at least ``min_obs_px``
    square and ``min_slots`` node rows (0: no padding)."""

    mm_per_obs_px: float = DEFAULT_MM_PER_OBS_PX
    min_obs_px: int = 0
    min_slots: int = 0

    def __post_init__(self) -> None:
        if not 0.01 <= self.mm_per_obs_px <= 100.0:
            raise ConfigError(f"obs_scale.mm_per_obs_px: expected 0.01–100 mm, got {self.mm_per_obs_px}")
        if self.min_obs_px < 0 or self.min_slots < 0:
            raise ConfigError(f"obs_scale: min_obs_px and min_slots must be ≥ 0, got "
                              f"{self.min_obs_px}, {self.min_slots}")

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> ObsScale:
        d = dict(d or {})
        unknown = sorted(set(d) - {"mm_per_obs_px", "min_obs_px", "min_slots"})
        if unknown:
            raise ConfigError(f"obs_scale: unknown key(s) {unknown}")
        return cls(**d)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def natural_px(self, canvas_px: int) -> int:
        """Overlap size of a ``canvas_px`` canvas at this scale (before padding)."""
        return max(8, round(canvas_px * CANVAS_MM_PER_PX / self.mm_per_obs_px))

    def overlap_px(self, canvas_px: int) -> int:
        return max(self.min_obs_px, self.natural_px(canvas_px))


def rescale_overlap(img: np.ndarray, natural: int, out: int) -> np.ndarray:
    """(C, h, w) uint8 → (C, out, out): resampled to ``natural`` px, zero-padded around."""
    img = np.asarray(img)
    if img.shape[1:] != (natural, natural):
        interp = cv2.INTER_AREA if natural < img.shape[1] else cv2.INTER_LINEAR
        img = np.stack([cv2.resize(ch, (natural, natural), interpolation=interp) for ch in img])
    if natural >= out:
        return img.astype(np.uint8)
    canvas = np.zeros((img.shape[0], out, out), np.uint8)
    o = (out - natural) // 2
    canvas[:, o:o + natural, o:o + natural] = img
    return canvas


def pad_rows(table: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` rows of ``table``, zero rows (``present`` = 0) past its end."""
    table = np.asarray(table, np.float32)
    if table.shape[0] >= n:
        return table
    return np.concatenate([table, np.zeros((n - table.shape[0], table.shape[1]), np.float32)])


def canvas_of(env: gym.Env) -> tuple[int, int, int]:
    """(canvas px, env overlap px, node slots) of a robodraw env (any wrappers)."""
    c = env.unwrapped.config
    return int(c.canvas_px), int(c.obs_size), int(c.j_max)


class ScaleFreeObservation(gym.Wrapper):
    """A robodraw env at a fixed mm per overlap px, with at least ``min_slots`` node rows.

    Observation: ``overlap`` (C, S, S), S = ``max(min_obs_px, canvas mm / mm_per_obs_px)``;
    ``nodes`` (max(j_max, min_slots), F); ``globals`` unchanged. Action: Δz and one Δl per
    row of ``nodes``; the rows past the env's slots are dropped, and the faithful task's
    stroke-level part is sent as zeros (this model acts with the thesis's levers only).
    """

    def __init__(self, env: gym.Env, mm_per_obs_px: float = DEFAULT_MM_PER_OBS_PX,
                 min_obs_px: int = 0, min_slots: int = 0) -> None:
        super().__init__(env)
        self.scale = ObsScale(float(mm_per_obs_px), int(min_obs_px), int(min_slots))
        canvas, _, j = canvas_of(env)
        inner = env.observation_space
        if not isinstance(inner, spaces.Dict) or "nodes" not in inner.spaces:
            raise ConfigError(f"ScaleFreeObservation: expected a robodraw Dict observation, got {inner}")
        self._natural = self.scale.natural_px(canvas)
        self._size = self.scale.overlap_px(canvas)
        self._rows = max(j, self.scale.min_slots)
        self._env_slots = j
        d: dict[str, spaces.Space] = {}
        for k in KEYS:
            if k not in inner.spaces:
                continue
            sp = inner[k]
            if k == "overlap":
                d[k] = spaces.Box(0, 255, (sp.shape[0], self._size, self._size), np.uint8)
            elif k == "nodes":
                d[k] = spaces.Box(0.0, 1.0, (self._rows, sp.shape[1]), np.float32)
            else:
                d[k] = sp
        self.observation_space = spaces.Dict(d)
        self.action_space = spaces.Box(-1.0, 1.0, (1 + self._rows,), np.float32)
        self._env_action = int(env.action_space.shape[0])

    def observation(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k in self.observation_space.spaces:
            if k == "overlap":
                out[k] = rescale_overlap(obs[k], self._natural, self._size)
            elif k == "nodes":
                out[k] = pad_rows(obs[k], self._rows)
            else:
                out[k] = np.asarray(obs[k], np.float32)
        return out

    def action(self, action: np.ndarray) -> np.ndarray:
        """The policy's (Δz, Δl per row) as the env's action: its own slots, zero tail."""
        a = np.asarray(action, np.float32).reshape(-1)[: 1 + self._env_slots]
        out = np.zeros(self._env_action, np.float32)
        out[: a.shape[0]] = a
        return out

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        return self.observation(obs), info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(self.action(action))
        return self.observation(obs), reward, terminated, truncated, info


def mixture_scale(env_id: str, variants: list[dict[str, Any]], mm_per_obs_px: float,
                  env_kwargs: dict[str, Any] | None = None) -> ObsScale:
    """The scale a :class:`CanvasMixture` pads every variant to: the largest overlap and the
    most slots among them (from the env id's registered settings; no env is built)."""
    import robodraw_env
    from robodraw_env.env_config import EnvConfig

    base = {**robodraw_env.ENV_VARIANTS.get(env_id, {}), **(env_kwargs or {})}
    default = EnvConfig()
    scale = ObsScale(mm_per_obs_px)
    size = slots = 0
    for v in variants:
        kw = {**base, **v}
        size = max(size, scale.overlap_px(int(kw.get("canvas_px", default.canvas_px))))
        slots = max(slots, int(kw.get("j_max", default.j_max)))
    return ObsScale(mm_per_obs_px, size, slots)


class CanvasMixture(gym.Env):
    """Training episodes on canvases of several sizes and slot counts behind one space.

    Each variant (``EnvConfig`` overrides, e.g. ``{canvas_px: 384, j_max: 48}``) is one env
    wrapped in :class:`ScaleFreeObservation` with the padding of the largest, so all share
    the observation and action space; every reset draws a variant with ``self.np_random``.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, env_id: str, variants: list[dict[str, Any]], mm_per_obs_px: float =
                 DEFAULT_MM_PER_OBS_PX, **env_kwargs: Any) -> None:
        import robodraw_env  # noqa: F401  (registers the ids in a child process)

        if not variants:
            raise ConfigError("canvas mixture: give at least one variant")
        self.scale = mixture_scale(env_id, variants, mm_per_obs_px, env_kwargs)
        raw = [gym.make(env_id, **{**env_kwargs, **v}) for v in variants]
        self.envs = [ScaleFreeObservation(e, mm_per_obs_px, self.scale.min_obs_px,
                                          self.scale.min_slots) for e in raw]
        self.variants = [dict(v) for v in variants]
        self.observation_space = self.envs[0].observation_space
        self.action_space = self.envs[0].action_space
        for e, v in zip(self.envs, variants):
            if e.observation_space != self.observation_space or e.action_space != self.action_space:
                raise ConfigError(f"canvas mixture: variant {v} has another space "
                                  f"({e.observation_space} vs {self.observation_space})")
        self._cur = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._cur = int(self.np_random.integers(len(self.envs)))
        obs, info = self.envs[self._cur].reset(seed=int(self.np_random.integers(2**31 - 1)),
                                               options=options)
        info["variant"] = self._cur
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        return self.envs[self._cur].step(action)

    def close(self) -> None:
        for e in self.envs:
            e.close()
