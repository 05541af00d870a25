"""robodraw_env: the Gymnasium env, its registration, the sim executor and vision.

Importing the package registers the env ids in :data:`ENV_IDS` (safe to import twice), so
``gymnasium.make("robodraw_env:robodraw/Draw-v0")`` works in a fresh (child) process.
"""

from __future__ import annotations

from typing import Any

import gymnasium

ENTRY_POINT = "robodraw_env.env:RoboDrawEnv"

#: id → keyword overrides of :class:`robodraw_env.env_config.EnvConfig`
ENV_VARIANTS: dict[str, dict[str, Any]] = {
    # camera image rectified with the simulator's true homography: the camera's blur, noise
    # and lighting are in the loop, the marker search and refinement are not
    "robodraw/Draw-v0": {},
    # training configuration: a 192 px canvas (same 0.3 mm/px scale), no camera, oracle ink
    "robodraw/DrawTrain-v0": {"canvas_px": 192, "obs_size": 64, "j_max": 24,
                              "stroke_metrics": False,
                              "rectification": "oracle", "render_camera": False},
    # the full vision pipeline at 580 × 580: markers → refinement once per episode
    "robodraw/DrawFull-v0": {"rectification": "vision"},
    # the faithful task: accepted only when it looks like the target (every stroke on its
    # centreline, as wide as its target, every end reached), with stroke-level corrections
    "robodraw/DrawFaithful-v0": {"acceptance": "faithful", "action": "strokes",
                                 "max_shortening_px": 10.0},
}
ENV_IDS: tuple[str, ...] = tuple(ENV_VARIANTS)


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS`; already-registered ids are left alone."""
    for env_id, kwargs in ENV_VARIANTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs))


register_envs()

__all__ = ["ENV_IDS", "ENV_VARIANTS", "register_envs"]
