"""Raster/ink → vector drawing plans: stroke extraction, junctions, stroke order, exports.

Knows nothing of the env, torch or Stable-Baselines3.
"""

from planners.errors import ConfigError, InputError, MissingExtraError, RobodrawError
from planners.types import Drawing, DrawingPlan, Junction, Stroke, TrajectoryStroke

__all__ = [
    "ConfigError",
    "Drawing",
    "DrawingPlan",
    "InputError",
    "Junction",
    "MissingExtraError",
    "RobodrawError",
    "Stroke",
    "TrajectoryStroke",
]
