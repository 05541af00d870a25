"""Small plans for the sim tests, generated in code."""

from __future__ import annotations

import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_env.sim.bench import synthetic_plan
from robodraw_env.sim.config import BrushConfig

PPM = 1.0 / 0.3  # px per mm, the thesis's case 1


def line(sid: int, a: tuple[float, float], b: tuple[float, float], z: float,
         step: float = 1.0) -> Stroke:
    a_, b_ = np.asarray(a, float), np.asarray(b, float)
    n = max(2, int(np.linalg.norm(b_ - a_) / step) + 1)
    t = np.linspace(0, 1, n)[:, None]
    return Stroke(sid, a_ + t * (b_ - a_), z_mm=z)


def plan_of(strokes: list[Stroke], shape: tuple[int, int] = (200, 200)) -> DrawingPlan:
    return DrawingPlan(shape, PPM, strokes)


def random_plan(rng: np.random.Generator, n: int = 30, size: int = 580,
                z: float = -1.2) -> DrawingPlan:
    """``n`` gently curved strokes of 40-200 px inside a ``size``² image (the bench's plan)."""
    return synthetic_plan(rng, n=n, size=size, z_mm=z)


# a brush whose offset effect is stronger than the fitted default's (the friction before the
# fit to the thesis's cases): a T drawn toward its bar on flat paper stays open at −0.9 mm
STRONG_OFFSET = BrushConfig(friction_coeff=0.35, preload_N=0.145, normal_stiffness_N_mm=0.05,
                            drag_Ns_m_per_mm=0.5)
