"""The brush twin: the simulated tuft with one fixed brush, standing in for a real one.

A twin is what a corrector rehearses on before the robot moves (``precompensate``): the same
tuft as :class:`SimExecutor`, but every episode uses the *same* brush — fitted to a real
brush's calibration sheet (:mod:`robodraw_env.sim.tuft_fit`), the library's mean brush, or
(in the sim test only) the real brush's true parameters — on flat paper, without a camera:
its ink is its picture. It is deterministic, so a rehearsal is repeatable and cheap.

``depth_offset_mm`` is what the real executions teach it between rehearsals: the depth the real
brush reaches beyond (or short of) the twin's at the same z — a board that stands higher,
paper that gives, a brush that swelled with ink (:func:`refit_depth`).
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from robodraw_core.configio import load_yaml
from robodraw_core.errors import ConfigError
from robodraw_env.sim import library
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig, SimConfig
from robodraw_env.sim.sim_executor import EpisodeParams, SimExecutor

#: what ``precompensate`` can rehearse on
TWIN_KINDS = ("fitted", "mean", "true")


def twin_config(base: SimConfig | None = None, paper_height_std_mm: float = 0.0) -> SimConfig:
    """The twin's sim settings: ``base``'s brush engine and canvas, no camera, no
    randomisation, flat paper (its unevenness is the real sheet's, unknown to the twin)."""
    base = base or SimConfig()
    paper = replace(base.paper, height_std_mm=paper_height_std_mm,
                    sheet_std_mm=min(base.paper.sheet_std_mm, paper_height_std_mm),
                    tilt_mm_per_100mm=0.0)
    return replace(base, paper=paper, render_camera=False,
                   randomize=replace(base.randomize, enabled=False))


class TwinExecutor(SimExecutor):
    """A :class:`SimExecutor` whose every episode has the brush ``brush`` (implements
    ``Executor``); ``name`` says which twin it is (fitted, mean, true) for the records."""

    calibration_rectification = "oracle"

    def __init__(self, brush: BrushParams, config: SimConfig | None = None,
                 name: str = "fitted") -> None:
        super().__init__(twin_config(config))
        self.brush = brush
        self.name = name
        self.depth_offset_mm = 0.0
        self.fit: dict[str, Any] | None = None  # how it was fitted (a fitted twin)

    def reset(self, rng: np.random.Generator) -> None:
        """The fixed brush on a fixed flat board (``rng`` is not used: a twin repeats)."""
        cam = self.config.camera
        self.episode = EpisodeParams(self.brush, self.config.paper.height_std_mm, 0, 0, cam.tilt_deg,
                                     cam.yaw_deg, cam.roll_deg, (0.0, 0.0), 0.0, 0.0,
                                     brush_name=f"twin:{self.name}")
        self._cache.clear()

    def execute(self, plan: Any, rng: np.random.Generator) -> Any:
        """Draw ``plan`` deeper by ``depth_offset_mm`` (the real brush's depth learned so far)."""
        if self.depth_offset_mm:
            plan = plan.copy()
            plan.z_offset_mm = float(plan.z_offset_mm - self.depth_offset_mm)
        return super().execute(plan, np.random.default_rng(0))

    def as_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "depth_offset_mm": round(self.depth_offset_mm, 4),
               "brush": self.brush.as_dict()}
        if self.fit is not None:
            out["fit"] = self.fit
        return out


def brush_config_from_params(p: BrushParams, base: BrushConfig | None = None) -> BrushConfig:
    """A :class:`BrushConfig` carrying ``p``'s values (the rest from ``base``)."""
    base = base or BrushConfig()
    names = {f.name for f in fields(BrushConfig)}
    vals = {k: v for k, v in p.as_dict().items() if k in names}
    return replace(base, **vals)


def mean_brush(base: BrushConfig | None = None, split: str = "train") -> BrushParams:
    """The library's mean brush of ``split`` on its mean paper: each scale factor the geometric
    mean over the split's brushes (and papers' friction and bleed), the lean pointing nowhere
    in particular (along +y, the default) — what a studio knows before it calibrates."""
    base = base or BrushConfig()
    brushes = library.entries("brush", split)
    papers = library.entries("paper", split)

    def gmean(vals: list[float]) -> float:
        return float(np.exp(np.mean(np.log(vals))))

    cfg = replace(base,
                  width_per_mm=base.width_per_mm * gmean([b.width_x for b in brushes]),
                  width_tip_mm=base.width_tip_mm * gmean([b.tip_x for b in brushes]),
                  stiffness_N_m=base.stiffness_N_m * gmean([b.stiffness_x for b in brushes]),
                  preload_N=base.preload_N * gmean([b.preload_x for b in brushes]),
                  contact_span_mm=base.contact_span_mm * gmean([b.span_x for b in brushes]),
                  lean_mm_per_mm=base.lean_mm_per_mm * gmean([b.lean_x for b in brushes]),
                  friction_coeff=base.friction_coeff * gmean([p.friction_x for p in papers]),
                  bleed_mm=float(np.mean([p.bleed_mm for p in papers])))
    return BrushParams.from_config(cfg)


def load_twin_brush(path: str | Path, base: BrushConfig | None = None) -> BrushParams:
    """A fitted brush from its YAML (``robodraw calibrate --fit-tuft`` writes it): the
    ``brush`` section's keys are :class:`BrushConfig` fields; a hardware profile that holds a
    ``twin`` section (``twin: {brush: {...}}``) is read from there."""
    raw = load_yaml(path)
    if isinstance(raw.get("twin"), dict):
        raw = raw["twin"]
    sec = raw.get("brush")
    if not isinstance(sec, dict):
        raise ConfigError(f"{path}: expected a 'brush' section of fitted brush parameters "
                          f"(BrushConfig fields), got keys {sorted(raw)}")
    base = base or BrushConfig()
    names = {f.name: f for f in fields(BrushConfig)}
    vals: dict[str, Any] = {}
    for k, v in sec.items():
        if k not in names:
            raise ConfigError(f"{path}: brush.{k}: not a brush parameter (known: "
                              f"{', '.join(sorted(names))})")
        if k in ("engine",):
            vals[k] = str(v)
            continue
        try:
            vals[k] = int(v) if k == "segments" else float(v)
        except (TypeError, ValueError):
            raise ConfigError(f"{path}: brush.{k}: expected a number, got {v!r}") from None
        lo, hi = names[k].metadata.get("range", (-np.inf, np.inf))
        if not lo <= vals[k] <= hi and k != "lean_dir_rad":
            raise ConfigError(f"{path}: brush.{k} = {vals[k]} is outside [{lo}, {hi}]")
    return BrushParams.from_config(replace(base, **vals))


def make_twin(kind: str, *, fitted: BrushParams | None = None, true: BrushParams | None = None,
              config: SimConfig | None = None) -> TwinExecutor:
    """A twin of ``kind`` (fitted, mean, true); ``fitted``/``true`` give its brush."""
    if kind not in TWIN_KINDS:
        raise ConfigError(f"twin: expected one of {TWIN_KINDS}, got {kind!r}")
    base = (config or SimConfig()).brush
    if kind == "mean":
        return TwinExecutor(mean_brush(base), config, "mean")
    brush = fitted if kind == "fitted" else true
    if brush is None:
        raise ConfigError(f"twin {kind!r}: no brush parameters given")
    return TwinExecutor(brush, config, kind)
