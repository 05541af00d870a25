"""Settings of the simulated executor: brush physics, paper, camera and domain randomisation.

Units are physical so that a fitted real brush can be dropped in: mm, s, g, N. Defaults are
chosen to reproduce the thesis's failures (chapter 5): broken traces at z = 0 on uneven paper,
line widths of ~1.2–2.1 mm between z = −0.9 and −1.8 mm (Fig 4.14), and open T junctions whose
gap (a few pixels at 0.3 mm/px) grows with depth (Fig 5.3), closed by 1–3 elongations of 3 px. ``configs/sim.yaml`` documents each value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from robodraw_core.configio import load_config, load_yaml


def _r(lo: float, hi: float) -> dict[str, tuple[float, float]]:
    return {"range": (lo, hi)}


@dataclass(frozen=True)
class BrushConfig:
    """The brush: a bristle tip dragged by the holder through a spring-damper, with paper friction.

    Tip dynamics (per axis, tip position x, holder h, penetration p ≥ 0):
    ``m ẍ = k (h − x) + c (ḣ − ẋ) − μ (N₀ + k_n p) · sign(ẋ) − c_v p ẋ`` while touching, with
    stick when the spring cannot overcome static friction; N₀ (``preload_N``) is the tip hairs'
    contact force at first touch, so even a light stroke ends short. Depth p = paper height − z + ``touch_mm``: at z = 0 the
    hair tips just reach a flat sheet and draw a hairline. The tip stops short of a stroke end by ``μ k_n p / k``
    (the offset effect) and trails the holder by ``(μ k_n p + c_v p v) / k`` while moving.
    """

    feed_mm_s: float = field(default=20.0, metadata=_r(0.5, 500.0))
    # > 0: the holder's speed in drawing pixels per second instead (feed_mm_s then only sets
    # the episode's random speed factor's centre): a robot that streams the drawing's points
    # at a fixed rate moves faster over a coarser drawing (robodraw_env.sim.sim_executor)
    feed_px_s: float = field(default=0.0, metadata=_r(0.0, 5000.0))
    accel_mm_s2: float = field(default=100.0, metadata=_r(0.0, 1e5))  # 0: constant feed
    mass_g: float = field(default=3.0, metadata=_r(1e-3, 100.0))
    stiffness_N_m: float = field(default=20.0, metadata=_r(0.1, 1e4))
    damping_Ns_m: float = field(default=0.05, metadata=_r(0.0, 1e3))
    friction_coeff: float = field(default=0.35303, metadata=_r(0.0, 5.0))
    normal_stiffness_N_mm: float = field(default=0.02732, metadata=_r(0.0, 100.0))
    preload_N: float = field(default=0.03395, metadata=_r(0.0, 100.0))
    drag_Ns_m_per_mm: float = field(default=0.57699, metadata=_r(0.0, 1e3))
    touch_mm: float = field(default=0.05, metadata=_r(0.0, 5.0))
    # the holder dwells, pressed, this long at a stroke end before lifting: the tip's lag
    # relaxes to the static offset (0: lift at once, the moving lag stays in the ink)
    dwell_s: float = field(default=0.15, metadata=_r(0.0, 5.0))
    approach_mm: float = field(default=0.8, metadata=_r(0.0, 20.0))  # pen-down ramp starts this high
    descent_mm: float = field(default=4.0, metadata=_r(0.0, 50.0))  # ... and reaches z this far in (0: plunge)
    width_tip_mm: float = field(default=0.3, metadata=_r(0.0, 10.0))
    width_per_mm: float = field(default=0.9, metadata=_r(0.0, 20.0))
    width_max_mm: float = field(default=5.0, metadata=_r(0.05, 50.0))
    drag_elongation: float = field(default=0.35, metadata=_r(0.0, 5.0))
    tuft_aspect: float = field(default=1.0, metadata=_r(0.2, 5.0))
    ink_density: float = field(default=0.95, metadata=_r(0.0, 1.0))
    bleed_mm: float = field(default=0.05, metadata=_r(0.0, 2.0))
    segments: int = field(default=3, metadata=_r(1, 12))  # tuft: bristle nodes in the chain
    root_compliance: float = field(default=0.6, metadata=_r(0.05, 1.0))  # share of the free bristle
    contact_span_mm: float = field(default=1.2, metadata=_r(0.0, 20.0))  # depth at which the highest belly node lays down
    bend_max_mm: float = field(default=3.7, metadata=_r(0.0, 50.0))  # the free bristle's bend limit (0: none)
    lean_mm_per_mm: float = field(default=0.25, metadata=_r(0.0, 5.0))  # splay of the pressed hairs off the ferrule axis
    lean_dir_rad: float = field(default=1.5708, metadata=_r(-7.0, 7.0))  # drawn per episode when randomised
    engine: Literal["tuft", "fast", "pymunk"] = "tuft"
    # the fast engine's constants, fitted to the tuft (robodraw_env.sim.surrogate)
    surrogate_friction_x: float = field(default=1.15, metadata=_r(0.05, 20.0))
    surrogate_elongation: float = field(default=0.13, metadata=_r(0.0, 5.0))
    step_mm: float = field(default=0.3, metadata=_r(0.01, 5.0))
    pymunk_dt_s: float = field(default=0.0005, metadata=_r(1e-5, 0.1))


@dataclass(frozen=True)
class PaperConfig:
    """Paper (and the board under it): a smooth random height field, albedo and texture.

    ``height_std_mm`` is the RMS of the height field; ``sheet_std_mm`` the part that is new on
    every fresh sheet (the rest, the board, persists through an episode).
    """

    height_std_mm: float = field(default=0.3, metadata=_r(0.0, 5.0))
    sheet_std_mm: float = field(default=0.08, metadata=_r(0.0, 5.0))
    correlation_mm: float = field(default=14.0, metadata=_r(0.5, 1000.0))
    tilt_mm_per_100mm: float = field(default=0.1, metadata=_r(0.0, 10.0))
    grid_mm: float = field(default=2.0, metadata=_r(0.1, 50.0))
    albedo: float = field(default=0.93, metadata=_r(0.05, 1.0))
    texture_std: float = field(default=0.015, metadata=_r(0.0, 0.5))
    margin_mm: float = field(default=25.0, metadata=_r(0.0, 200.0))
    marks: Literal["both", "crosses", "aruco", "none"] = "both"


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole camera looking at the sheet from one side (thesis Fig 2.6).

    ``tilt_deg`` is the angle between the optical axis and the sheet's normal (the thesis's
    "roughly 30 degrees"; its measured homographies foreshorten the far edge by ~0.85, which
    matches a 30° tilt from the normal). ``fill`` is the fraction of the sensor width the sheet
    spans. ``k1`` adds radial distortion (then ``H_true`` ignores it and is only approximate).
    """

    width_px: int = field(default=768, metadata=_r(32, 8192))
    height_px: int = field(default=576, metadata=_r(32, 8192))
    tilt_deg: float = field(default=30.0, metadata=_r(0.0, 75.0))
    yaw_deg: float = field(default=0.0, metadata=_r(-180.0, 180.0))
    roll_deg: float = field(default=0.0, metadata=_r(-45.0, 45.0))
    fill: float = field(default=0.94, metadata=_r(0.1, 1.5))
    blur_sigma_px: float = field(default=0.7, metadata=_r(0.0, 10.0))
    noise_std: float = field(default=2.5, metadata=_r(0.0, 64.0))
    light_gradient: float = field(default=0.2, metadata=_r(0.0, 0.9))
    vignetting: float = field(default=0.15, metadata=_r(0.0, 0.9))
    exposure: float = field(default=235.0, metadata=_r(1.0, 255.0))
    background: float = field(default=45.0, metadata=_r(0.0, 255.0))
    k1: float = field(default=0.0, metadata=_r(-1.0, 1.0))
    color: bool = False


@dataclass(frozen=True)
class RandomizeConfig:
    """Per-episode domain randomisation: relative spreads (log-uniform ±) and absolute ones."""

    enabled: bool = True
    library: Literal["train", "val", "test", "all", "none"] = "all"  # brushes and papers drawn from
    lean_rel: float = field(default=0.5, metadata=_r(0.0, 2.0))
    stiffness_rel: float = field(default=0.15, metadata=_r(0.0, 2.0))
    damping_rel: float = field(default=0.2, metadata=_r(0.0, 2.0))
    friction_rel: float = field(default=0.15, metadata=_r(0.0, 2.0))
    width_rel: float = field(default=0.08, metadata=_r(0.0, 2.0))
    ink_rel: float = field(default=0.04, metadata=_r(0.0, 1.0))
    feed_rel: float = field(default=0.1, metadata=_r(0.0, 2.0))
    paper_height_rel: float = field(default=0.3, metadata=_r(0.0, 2.0))
    camera_tilt_deg: float = field(default=4.0, metadata=_r(0.0, 45.0))
    camera_yaw_deg: float = field(default=3.0, metadata=_r(0.0, 180.0))
    camera_roll_deg: float = field(default=2.0, metadata=_r(0.0, 45.0))
    camera_shift_frac: float = field(default=0.02, metadata=_r(0.0, 0.5))
    light_rel: float = field(default=0.5, metadata=_r(0.0, 2.0))


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulated executor needs.

    ``render_camera=False`` (fast training) skips the camera: ``captured`` is then the ink in
    the reference frame as a uint8 picture and ``H_true`` the identity. ``canvas_px_per_mm``
    sets the ink canvas resolution (``None`` = the plan's px_per_mm); ``supersample`` draws
    the ink that many times finer and area-averages it (anti-aliased coverage).
    """

    brush: BrushConfig = field(default_factory=BrushConfig)
    paper: PaperConfig = field(default_factory=PaperConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    randomize: RandomizeConfig = field(default_factory=RandomizeConfig)
    render_camera: bool = True
    canvas_px_per_mm: float | None = field(default=None, metadata=_r(0.1, 100.0))
    supersample: int = field(default=2, metadata=_r(1, 8))


DEFAULT_CONFIG_PATH = Path(__file__).resolve().parents[2] / "configs" / "sim.yaml"


def load_sim_config(path: str | Path | None = None, section: str | None = None) -> SimConfig:
    """Load a :class:`SimConfig` from ``path`` (default: built-in defaults, no file).

    The file's top-level keys are SimConfig's; a file whose only key is ``sim`` (a section
    of a larger config) is read from that section. ``section`` names another one."""
    if path is None:
        return SimConfig()
    if section is None:
        raw = load_yaml(path)
        if set(raw) == {"sim"}:
            section = "sim"
    return load_config(SimConfig, path, section)


def training_config(base: SimConfig | None = None) -> SimConfig:
    """The fast configuration used for RL training: no camera, coarser integration."""
    from dataclasses import replace

    base = base or SimConfig()
    return replace(base, render_camera=False, supersample=1,
                   brush=replace(base.brush, engine="fast",
                                 step_mm=max(base.brush.step_mm, 0.6)))
