"""Settings of the GA stroke generator (thesis §6.4) and their loading from YAML.

One frozen dataclass serves the GA, its pressure polish, the skeleton walk and the conversion
of pressure to depth, so every planner of a stroke reads the same templates and brush model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from planners.brush_templates import BrushLibrary
from robodraw_core.configio import load_config
from robodraw_core.errors import ConfigError

CurveKind = Literal["bezier", "catmull_rom"]


@dataclass(frozen=True)
class StrokeGAConfig:
    """Settings of the GA stroke generator; defaults follow thesis §6.4 (Result 3–6)."""

    template: Literal["circular_spray", "water_drop", "water_drop_spray"] = "circular_spray"
    n_templates: int = field(default=50, metadata={"range": (2, 1000)})
    min_template_px: float = field(default=2.0, metadata={"range": (0.5, 1000.0)})
    max_template_px: float = field(default=100.0, metadata={"range": (1.0, 5000.0)})
    # False: the thesis's fixed 2..100 px library (grown only if too small)
    fit_library: bool = True
    pres_min: int = field(default=1, metadata={"range": (0, 1000)})
    pres_max: int = field(default=50, metadata={"range": (1, 1000)})
    n_pressure: int = field(default=20, metadata={"range": (2, 200)})
    regions: tuple[float, float, float] = field(default=(0.35, 0.65, 0.85),
                                                metadata={"range": (0.0, 10.0)})
    weights: tuple[float, float, float, float, float] = field(default=(3.0, 1.0, 1.0, 3.0, 1.0),
                                                              metadata={"range": (0.0, 1e6)})
    n_ind: int = field(default=60, metadata={"range": (4, 10000)})
    n_gen: int = field(default=151, metadata={"range": (0, 100000)})
    p_s: float = field(default=0.7, metadata={"range": (0.01, 1.0)})
    p_c: float = field(default=0.7, metadata={"range": (0.0, 1.0)})
    # p_m = mutation / l_bit
    mutation: float = field(default=0.7, metadata={"range": (0.0, 100.0)})
    n_crossover_points: int = field(default=2, metadata={"range": (1, 64)})
    selective_pressure: float = field(default=2.0, metadata={"range": (1.0, 2.0)})
    n_curve_points: int = field(default=200, metadata={"range": (2, 100000)})
    curve: CurveKind = "catmull_rom"
    # candidate-point spacing, the thesis's "inv" (3 there)
    cp_spacing_px: float = field(default=2.0, metadata={"range": (0.25, 100.0)})
    # 0: from the stroke length
    n_groups: int = field(default=0, metadata={"range": (0, 1000)})
    max_groups: int = field(default=23, metadata={"range": (2, 1000)})
    lateral: float = field(default=0.6, metadata={"range": (0.0, 5.0)})
    end_reach: float = field(default=2.0, metadata={"range": (0.0, 20.0)})
    # visit skeleton side branches longer than this × the local half-width (0: never)
    excursion_min: float = field(default=0.6, metadata={"range": (0.0, 100.0)})
    seed_fraction: float = field(default=0.5, metadata={"range": (0.0, 1.0)})
    polish_pressure: bool = True
    """After the GA: per-point pressure along its trajectory from the stroke's width there,
    where that paints better than the pressure points (not in the thesis: 20 genes)."""
    fallback: bool = True
    """plan_stroke: plan by the skeleton walk (False: the from-scratch GA alone)."""
    scratch_ga: bool = False
    """plan_stroke: also run the chapter-6 GA from scratch and keep it where it paints better.
    Off by default: it costs ~13 s a stroke and beat the walk's GA on 0 of 24 report strokes."""
    refine_walk: bool = True
    """plan_stroke: the skeleton walk it compares the GA with is first refined by the GA
    started from it (``planners.stroke_walk_ga``): never below the walk."""
    walk_ga_knots: int = field(default=12, metadata={"range": (2, 200)})
    walk_ga_lateral_px: float = field(default=2.0, metadata={"range": (0.0, 50.0)})
    walk_ga_pressure_levels: float = field(default=4.0, metadata={"range": (0.0, 50.0)})
    walk_ga_end_step_px: float = field(default=1.0, metadata={"range": (0.0, 20.0)})
    """The walk's GA: knots along the walk, each moving the trajectory across it by up to
    ±lateral px and its pressure by ±levels; each end may run on by up to 7 steps."""
    walk_ga_n_ind: int = field(default=30, metadata={"range": (2, 10000)})
    walk_ga_n_gen: int = field(default=30, metadata={"range": (0, 100000)})
    ls_pressure: bool = True
    """Seed pressure by least squares along the whole seed curve (False: sampled at the
    pressure points only)."""
    ga_max_side_px: int = field(default=128, metadata={"range": (16, 4096)})
    # strokes thinner than this are generated on an upsampled copy
    min_work_width_px: float = field(default=8.0, metadata={"range": (0.0, 100.0)})
    # floor on the median width at GA size (0: off)
    ga_min_width_px: float = field(default=0.0, metadata={"range": (0.0, 1000.0)})
    # vertices of the template outline at GA size
    ga_vertices: int = field(default=12, metadata={"range": (6, 256)})
    # stamp spacing at the evaluated size
    stamp_spacing_px: float = field(default=1.0, metadata={"range": (0.1, 20.0)})
    # local search after the GA (0 = the thesis's plain GA), at up to refine_max_side_px
    refine_rounds: int = field(default=30, metadata={"range": (0, 100000)})
    refine_max_side_px: int = field(default=512, metadata={"range": (16, 8192)})
    # pressure → depth: the footprint's width (mm) grows by width_per_mm_depth per mm pressed
    px_per_mm: float = field(default=1.0 / 0.3, metadata={"range": (1e-3, 1e4)})
    tip_width_mm: float = field(default=0.2, metadata={"range": (0.0, 100.0)})
    width_per_mm_depth: float = field(default=1.15, metadata={"range": (1e-3, 1e3)})
    max_depth_mm: float = field(default=15.0, metadata={"range": (0.0, 150.0)})

    def __post_init__(self) -> None:
        r1, r2, _ = self.regions
        if abs(r1 + r2 - 1.0) > 1e-6:
            raise ConfigError(f"regions: inner + outer must cover the stroke (R1 + R2 = 1), got "
                              f"{r1} + {r2}")
        if self.pres_max <= self.pres_min:
            raise ConfigError(f"pres_max must exceed pres_min, got "
                              f"[{self.pres_min}, {self.pres_max}]")

    def library(self, max_width_px: float = 0.0) -> BrushLibrary:
        """The template library; grown (same count, larger top size) if the stroke is wider."""
        if self.pres_max <= self.pres_min:
            raise ConfigError(f"pres_max must exceed pres_min, got "
                              f"[{self.pres_min}, {self.pres_max}]")
        pres = (float(self.pres_min), float(self.pres_max))
        lib = BrushLibrary(self.template, self.n_templates, self.min_template_px,
                           self.max_template_px, *pres)
        need = 1.15 * max_width_px / lib.aspect
        if self.fit_library and max_width_px > 0:
            # same number of templates, spread over the sizes this stroke needs: finer steps
            return BrushLibrary(self.template, self.n_templates, self.min_template_px,
                                max(need, 2 * self.min_template_px), *pres)
        if need > lib.max_size_px:
            lib = BrushLibrary(self.template, self.n_templates, self.min_template_px, need, *pres)
        return lib

    def depth_mm(self, width_px: np.ndarray) -> np.ndarray:
        """Depth (≤ 0 presses) that gives a footprint ``width_px`` wide, by the linear brush
        model ``z = -(width - tip_width_mm) / width_per_mm_depth`` (thesis Fig 4.14)."""
        width_mm = width_px / self.px_per_mm
        return -np.clip((width_mm - self.tip_width_mm) / self.width_per_mm_depth, 0.0,
                        self.max_depth_mm)


def load_stroke_config(path: str | Path | None = None,
                       overrides: dict[str, Any] | None = None) -> StrokeGAConfig:
    """``StrokeGAConfig`` from a YAML file's ``stroke`` section (or the defaults)."""
    return load_config(StrokeGAConfig, path, "stroke" if path is not None else None, overrides)
