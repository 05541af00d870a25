"""Typed configuration of the drawing env (``configs/env.yaml`` holds the defaults)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Rectification = Literal["oracle", "oracle_h", "vision"]
QualityMetric = Literal["f1", "iou"]
OverflowPolicy = Literal["merge", "error"]
Split = Literal["all", "train", "val", "test"]
ZStart = Literal["fixed", "calibrated"]
Acceptance = Literal["thesis", "faithful"]
ActionMode = Literal["junctions", "strokes"]
RehearseMode = Literal["first", "every"]


@dataclass(frozen=True)
class FaithfulConfig:
    """The faithful acceptance ("looks like the target"), judged per stroke and per end in the
    rectified image. One camera pixel (0.3 mm at 580 px) bounds what can be told apart, so the
    width and the tolerant F1 are never judged finer than that."""

    end_short_mm: float = field(default=1.0, metadata={"range": (0.0, 20.0)})  # free end reached within
    end_over_mm: float = field(default=1.0, metadata={"range": (0.0, 20.0)})  # ... and not overshot by more
    width_tolerance: float = field(default=0.15, metadata={"range": (0.0, 10.0)})  # median width within ±15 % ...
    width_tolerance_mm: float = field(default=0.3, metadata={"range": (0.0, 10.0)})  # ... or one camera px
    centreline_mm: float = field(default=0.5, metadata={"range": (0.0, 20.0)})  # p95 distance within ...
    centreline_width_frac: float = field(default=0.25, metadata={"range": (0.0, 10.0)})  # ... or width / 4
    min_coverage: float = field(default=0.95, metadata={"range": (0.0, 1.0)})  # of a stroke's sections inked
    tolerance_mm: float = field(default=0.3, metadata={"range": (0.0, 10.0)})  # tolerant F1's match distance


@dataclass(frozen=True)
class RewardConfig:
    """Reward = quality gain of this execution − a per-execution cost (paper and time).

    Quality q = ``w_overlap``·(F1 or IoU) + ``w_junctions``·(connected fraction)
    + ``w_ends``·(covered fraction); an accepted execution adds ``accept_bonus``.
    """

    metric: QualityMetric = "f1"
    w_overlap: float = field(default=1.0, metadata={"range": (0.0, 10.0)})
    w_junctions: float = field(default=0.5, metadata={"range": (0.0, 10.0)})
    w_ends: float = field(default=0.25, metadata={"range": (0.0, 10.0)})
    execution_cost: float = field(default=0.05, metadata={"range": (0.0, 10.0)})
    accept_bonus: float = field(default=0.5, metadata={"range": (0.0, 100.0)})


@dataclass(frozen=True)
class EnvConfig:
    """Everything that shapes an episode.

    ``j_max`` node slots (junctions + free ends); more nodes than slots are merged into
    shared slots by proximity (``node_overflow="merge"``, reported in ``info``) or refused
    (``"error"``) — never dropped. Actions in [−1, 1] are scaled by ``dz_max_mm`` and
    ``dl_max_px``. ``rectification``: ``"oracle"`` reads the simulator's ground-truth ink
    (fast training), ``"oracle_h"`` warps the camera image with the true homography,
    ``"vision"`` runs the full pipeline (markers → refinement) once per episode — the camera
    does not move within one — and reuses H, as the thesis does.
    """

    corpus: str = "synthetic"
    canvas_px: int = field(default=580, metadata={"range": (64, 4096)})
    line_width_px: int = field(default=3, metadata={"range": (1, 50)})  # generated drawings' width ...
    line_width_px_max: int = field(default=12, metadata={"range": (0, 50)})  # ... up to this (0: fixed)
    split: Split = "all"  # drawings, brushes and papers drawn from this split (robodraw_env.splits)
    j_max: int = field(default=48, metadata={"range": (1, 1024)})
    node_overflow: OverflowPolicy = "merge"
    max_iterations: int = field(default=10, metadata={"range": (1, 1000)})
    dz_max_mm: float = field(default=4.5, metadata={"range": (0.01, 20.0)})  # reach [z_min, z_max] in one step
    dl_max_px: float = field(default=16.0, metadata={"range": (0.1, 100.0)})  # the largest gap the sim makes
    z_initial_mm: float = field(default=0.0, metadata={"range": (-10.0, 5.0)})
    z_start: ZStart = "fixed"  # fixed: z_initial_mm (thesis); calibrated: from the brush's width curve
    z_min_mm: float = field(default=-4.0, metadata={"range": (-20.0, 0.0)})
    z_max_mm: float = field(default=0.5, metadata={"range": (-5.0, 10.0)})
    max_elongation_px: float = field(default=30.0, metadata={"range": (0.0, 500.0)})
    max_shortening_px: float = field(default=0.0, metadata={"range": (0.0, 500.0)})  # trim ends (0: thesis, never shorter)
    obs_size: int = field(default=128, metadata={"range": (64, 1024)})
    rectification: Rectification = "oracle_h"
    thickness_threshold: float = field(default=0.3, metadata={"range": (0.0, 100.0)})
    thickness_upper: float = field(default=2.5, metadata={"range": (0.0, 1000.0)})
    min_iou: float = field(default=0.45, metadata={"range": (0.0, 1.0)})
    require_ends_covered: bool = False
    render_camera: bool = True
    randomize: bool = True
    sim_config: str = ""
    reward: RewardConfig = RewardConfig()
    # --- the faithful task: acceptance per stroke, and stroke-level corrections
    acceptance: Acceptance = "thesis"  # thesis (§5.2, Draw-v0) | faithful (per stroke and end)
    action: ActionMode = "junctions"  # junctions (Δz, Δl per node) | strokes (+ Δz and offsets per stroke)
    stroke_metrics: bool = True  # measure every stroke (info, compare); off for the fast training env
    s_max: int = field(default=40, metadata={"range": (1, 1024)})  # stroke slots (action: strokes)
    stations: int = field(default=8, metadata={"range": (1, 16)})  # K lateral stations per stroke
    dz_stroke_max_mm: float = field(default=1.0, metadata={"range": (0.01, 10.0)})  # per-stroke Δz per step
    dz_stroke_range_mm: float = field(default=2.0, metadata={"range": (0.0, 10.0)})  # |stroke Δz| at most
    lateral_max_mm: float = field(default=3.5, metadata={"range": (0.01, 10.0)})  # offset per step: the sim's worst deviation
    lateral_range_mm: float = field(default=4.0, metadata={"range": (0.0, 20.0)})  # |offset| at most
    faithful: FaithfulConfig = FaithfulConfig()
    # --- the brush twin (robodraw_env.rehearsal): the corrector rehearses on it first
    precompensate: int = field(default=0, metadata={"range": (0, 100)})  # twin executions before a real one (0: none)
    rehearse: RehearseMode = "every"  # first: before the first real execution only | every: before each
    twin: str = "auto"  # auto (the robot profile's twin_brush, else fit) | fit (a calibration sheet per episode) | mean | true (sim only) | PATH (brush YAML)

    def __post_init__(self) -> None:
        from robodraw_core.errors import ConfigError

        if self.z_min_mm >= self.z_max_mm:
            raise ConfigError(f"z_min_mm ({self.z_min_mm}) must be below z_max_mm ({self.z_max_mm})")
        if not self.z_min_mm <= self.z_initial_mm <= self.z_max_mm:
            raise ConfigError(f"z_initial_mm ({self.z_initial_mm}) must lie in "
                              f"[{self.z_min_mm}, {self.z_max_mm}]")
        if self.thickness_upper <= self.thickness_threshold:
            raise ConfigError(f"thickness_upper ({self.thickness_upper}) must exceed "
                              f"thickness_threshold ({self.thickness_threshold})")
