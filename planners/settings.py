"""All planner settings in one typed config, read from ``configs/planner.yaml`` by default."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from planners.export_gcode import GcodeConfig
from planners.extract import ExtractConfig
from planners.order import OrderConfig
from robodraw_core.configio import load_config


@dataclass(frozen=True)
class ImageConfig:
    """How a raster becomes ink: scale, threshold and polarity."""

    px_per_mm: float = field(default=1 / 0.3, metadata={"range": (1e-3, 1e4)})
    threshold: str | int = "otsu"
    polarity: Literal["auto", "dark_on_light", "light_on_dark"] = "auto"


@dataclass(frozen=True)
class PlannerConfig:
    image: ImageConfig = field(default_factory=ImageConfig)
    extract: ExtractConfig = field(default_factory=ExtractConfig)
    order: OrderConfig = field(default_factory=OrderConfig)
    gcode: GcodeConfig = field(default_factory=GcodeConfig)


def default_config_path() -> Path:
    from configs import config_path

    return config_path("planner")


def load_planner_config(path: str | Path | None = None) -> PlannerConfig:
    """The planner config from ``path`` (default: the bundled ``configs/planner.yaml``)."""
    return load_config(PlannerConfig, path if path is not None else default_config_path())
