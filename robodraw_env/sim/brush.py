"""Brush-tip dynamics: the bristle tip dragged by the holder through springs, dampers and friction.

Thesis §5.1: pressing harder spreads the bristles (wider line) and makes the tip reach its
equilibrium shape only after a delay set by the bristles' elasticity, so it lags the holder,
cuts corners and stops short at stroke ends — the *offset effect*, stronger at higher pressure
(Fig 5.3). The model, per tip (units mm, s, g; forces g·mm/s² = µN):

    m ẍ = k (h − x) + c (ḣ − ẋ) − c_v p ẋ − F,   |F| ≤ μ (N₀ + k_n p)   (Coulomb, with stick)

h is the holder, p the depth below the paper surface (≤ 0: not touching, no friction), N₀ the
hair tips' contact force at first touch. Static friction holds the tip once the spring is
within r = μ (N₀ + k_n p) / k of it, so a stroke ends r short; while moving at speed v the tip
trails by (μ (N₀ + k_n p) + c_v p v) / k; it settles with time constant (c + c_v p) / k.

Two engines integrate the same equations: ``simulate_pymunk`` (pymunk bodies: a kinematic
holder, a dynamic tip on a ``DampedSpring``, friction as a ``PivotJoint`` to the static body with
``max_bias = 0`` and ``max_force = μ (N₀ + k_n p)``) is the physical reference; ``simulate_fast`` is a
vectorised implicit integrator of the same model, stepping every stroke of a plan at once, stable
at any step, and used by default because it is ~100× faster. A test keeps them in agreement.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from robodraw_env.sim.config import BrushConfig

N_TO_UNITS = 1e6  # 1 N = 1e6 g·mm/s²
N_PER_M_TO_UNITS = 1e3  # 1 N/m = 1e3 g/s²  (and 1 N·s/m = 1e3 g/s)


@dataclass(frozen=True)
class BrushParams:
    """One episode's brush, in physical units (after domain randomisation)."""

    feed_mm_s: float
    mass_g: float
    stiffness_N_m: float
    damping_Ns_m: float
    friction_coeff: float
    normal_stiffness_N_mm: float
    preload_N: float
    drag_Ns_m_per_mm: float
    width_tip_mm: float
    width_per_mm: float
    width_max_mm: float
    drag_elongation: float
    tuft_aspect: float
    ink_density: float
    bleed_mm: float
    segments: int = 4
    accel_mm_s2: float = 100.0
    lean_mm_per_mm: float = 0.25
    lean_dir_rad: float = 1.5708
    root_compliance: float = 0.6
    contact_span_mm: float = 1.2
    bend_max_mm: float = 3.7
    surrogate_friction_x: float = 1.0
    surrogate_elongation: float = 0.13

    @classmethod
    def from_config(cls, cfg: BrushConfig) -> BrushParams:
        names = cls.__dataclass_fields__
        return cls(**{k: (int(getattr(cfg, k)) if k == "segments" else float(getattr(cfg, k)))
                      for k in names})

    # --- internal units -------------------------------------------------------------------
    @property
    def k(self) -> float:
        return self.stiffness_N_m * N_PER_M_TO_UNITS

    @property
    def c(self) -> float:
        return self.damping_Ns_m * N_PER_M_TO_UNITS

    @property
    def cv(self) -> float:
        return self.drag_Ns_m_per_mm * N_PER_M_TO_UNITS

    @property
    def friction_per_mm(self) -> float:
        """Maximum static friction force per mm of depth (g·mm/s² per mm)."""
        return self.friction_coeff * self.normal_stiffness_N_mm * N_TO_UNITS

    @property
    def friction_preload(self) -> float:
        """Friction force of the hair tips at first touch (g·mm/s²)."""
        return self.friction_coeff * self.preload_N * N_TO_UNITS

    def friction_force(self, depth_mm: np.ndarray) -> np.ndarray:
        """Maximum static friction (g·mm/s²) at depth ``depth_mm``; 0 when not touching."""
        p = np.asarray(depth_mm, float)
        return np.where(p > 0, self.friction_preload + self.friction_per_mm * p, 0.0)

    # --- closed forms (what the fit recovers) ---------------------------------------------
    def end_offset_mm(self, depth_mm: float | np.ndarray) -> np.ndarray:
        """How far the tip stops short of a stroke end at depth ``depth_mm`` (settled)."""
        return self.friction_force(depth_mm) / self.k

    def steady_lag_mm(self, depth_mm: float | np.ndarray, speed_mm_s: float) -> np.ndarray:
        """Lag behind the holder on a long straight line at constant speed."""
        p = np.maximum(depth_mm, 0.0)
        return (self.friction_force(p) + self.cv * p * speed_mm_s) / self.k

    def settle_time_s(self, depth_mm: float) -> float:
        return (self.c + self.cv * max(depth_mm, 0.0)) / self.k

    def width_mm(self, depth_mm: np.ndarray) -> np.ndarray:
        """Footprint width across the stroke vs depth (the calibration curve, Fig 4.14)."""
        p = np.asarray(depth_mm, float)
        w = np.minimum(self.width_tip_mm + self.width_per_mm * np.maximum(p, 0.0),
                       self.width_max_mm) + self.bleed_mm
        return np.where(p > 0, w, 0.0)

    def as_dict(self) -> dict[str, float]:
        return {k: (v if isinstance(v, int) else round(v, 6)) for k, v in asdict(self).items()}


def resample(points: np.ndarray, step: float, *values: np.ndarray | None
             ) -> tuple[np.ndarray, list[np.ndarray | None]]:
    """Resample a polyline at arc-length spacing ``step`` (ends kept), with per-point values."""
    pts = np.asarray(points, float)
    if len(pts) < 2:
        return pts.copy(), [None if v is None else np.asarray(v, float).copy() for v in values]
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1]
    if total <= 0:
        return pts[:1].copy(), [None if v is None else np.asarray(v, float)[:1] for v in values]
    n = max(2, int(np.ceil(total / step)) + 1)
    t = np.linspace(0.0, total, n)
    out = np.stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])], axis=1)
    vals = [None if v is None else np.interp(t, s, np.asarray(v, float)) for v in values]
    return out, vals


def _pad(arrays: list[np.ndarray], n: int) -> np.ndarray:
    """Stack ragged (Ni, ...) arrays to (n, S, ...) repeating each last row (holder waits)."""
    tail = arrays[0].shape[1:]
    out = np.empty((n, len(arrays)) + tail)
    for j, a in enumerate(arrays):
        out[: len(a), j] = a
        out[len(a):, j] = a[-1]
    return out


def simulate_fast(holders: list[np.ndarray], depths: list[np.ndarray], params: BrushParams,
                  dt: float, settle_steps: int) -> list[np.ndarray]:
    """Tip positions (Ni + settle_steps, 2) for each stroke, all strokes stepped together.

    ``holders[i]`` is the holder path (Ni, 2) in mm sampled every ``dt`` s, ``depths[i]`` the
    depth below the paper (Ni,) at each sample; each stroke starts with the tip at rest under
    the holder, and after the last sample the holder waits ``settle_steps`` steps, still pressed.
    """
    if not holders:
        return []
    lens = np.array([len(h) for h in holders])
    n = int(lens.max()) + settle_steps
    H = _pad(holders, n)  # (n, S, 2)
    P = np.maximum(_pad([d[:, None] for d in depths], n)[..., 0], 0.0)  # (n, S)
    # 2-D vectors as complex numbers: one ufunc call per operation for all strokes
    Hc = H[..., 0] + 1j * H[..., 1]  # (n, S)
    HVc = np.zeros_like(Hc)
    HVc[1:] = (Hc[1:] - Hc[:-1]) / dt
    m, k, c = params.mass_g, params.k, params.c
    denom = m / dt + k * dt + c + params.cv * P  # implicit spring + dampers, (n, S)
    A = (k * Hc + c * HVc) / denom
    B = (m / dt) / denom
    Ck = k / denom
    meff = dt * denom
    jmax = params.friction_force(P) * dt  # friction impulse available per step
    x = Hc[0].copy()
    v = np.zeros_like(x)
    out = np.empty_like(Hc)
    out[0] = x
    for i in range(1, n):
        vn = B[i] * v + A[i] - Ck[i] * x
        mom = np.abs(vn) * meff[i]
        # Coulomb: remove up to jmax of momentum; stick if friction can absorb all of it
        v = vn * np.maximum(1.0 - jmax[i] / np.maximum(mom, 1e-300), 0.0)
        x = x + dt * v
        out[i] = x
    res = np.stack([out.real, out.imag], axis=-1)
    return [res[: lens[j] + settle_steps, j].copy() for j in range(len(holders))]


def simulate_pymunk(holders: list[np.ndarray], depths: list[np.ndarray], params: BrushParams,
                    dt: float, settle_steps: int, substep_dt: float = 0.0005) -> list[np.ndarray]:
    """The same model as :func:`simulate_fast` built from pymunk bodies and constraints.

    One space holds every stroke's holder (kinematic) and tip (dynamic, on a
    ``DampedSpring``); paper friction is a ``PivotJoint`` from the static body with
    ``max_bias = 0`` whose ``max_force`` follows the depth; viscous paper drag is an implicit
    velocity update. Tips are sampled at the holder samples' times.
    """
    import pymunk

    if not holders:
        return []
    lens = np.array([len(h) for h in holders])
    n = int(lens.max()) + settle_steps
    H = _pad(holders, n)
    P = np.maximum(_pad([d[:, None] for d in depths], n)[..., 0], 0.0)
    F = params.friction_force(P)
    # the drag is applied outside pymunk's solver (a velocity update): keep its step small
    stiff = params.c + params.cv * float(P.max()) + 1e-9
    substep_dt = min(substep_dt, 0.05 * params.mass_g / stiff)
    sub = max(1, int(np.ceil(dt / substep_dt)))
    h_dt = dt / sub
    space = pymunk.Space()
    space.iterations = 20
    tips, holds, fricts = [], [], []
    drag_coef = [0.0] * len(holders)
    m = params.mass_g
    moment = pymunk.moment_for_circle(m, 0, 0.5)

    def make_vel_func(j: int):  # noqa: ANN202 - pymunk callback
        def vel(body: pymunk.Body, gravity: tuple[float, float], damping: float, step: float) -> None:
            pymunk.Body.update_velocity(body, gravity, 1.0, step)
            body.velocity = body.velocity / (1.0 + step * drag_coef[j] / m)
            body.angular_velocity = 0.0
        return vel

    for j in range(len(holders)):
        hb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        hb.position = tuple(H[0, j])
        tb = pymunk.Body(m, moment)
        tb.position = tuple(H[0, j])
        tb.velocity_func = make_vel_func(j)
        spring = pymunk.DampedSpring(hb, tb, (0, 0), (0, 0), 0.0, params.k, params.c)
        fr = pymunk.PivotJoint(space.static_body, tb, (0, 0), (0, 0))
        fr.max_bias = 0.0
        fr.max_force = 0.0
        space.add(hb, tb, spring, fr)
        tips.append(tb)
        holds.append(hb)
        fricts.append(fr)
    out = np.empty_like(H)
    out[0] = H[0]
    for i in range(1, n):
        for s in range(sub):
            a = (s + 1) / sub
            target = H[i - 1] * (1 - a) + H[i] * a
            vel = (H[i] - H[i - 1]) / dt
            for j in range(len(holders)):
                holds[j].position = (float(target[j, 0]), float(target[j, 1]))
                holds[j].velocity = (float(vel[j, 0]), float(vel[j, 1]))
                fricts[j].max_force = float(F[i, j])
                drag_coef[j] = float(params.cv * P[i, j])
            space.step(h_dt)
        for j in range(len(holders)):
            out[i, j] = tips[j].position
    return [out[: lens[j] + settle_steps, j].copy() for j in range(len(holders))]
