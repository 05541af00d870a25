"""Behaviour of the simulated brush (thesis §5.1–5.3): offset effect, width, paper, 5 DOF."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy import ndimage

from robodraw_env.sim import BrushConfig, PaperConfig, RandomizeConfig, SimConfig, SimExecutor
from robodraw_env.sim.brush import BrushParams, simulate_fast, simulate_pymunk
from tests.sim_helpers import PPM, STRONG_OFFSET, line, plan_of

FLAT = SimConfig(paper=PaperConfig(height_std_mm=0.0, sheet_std_mm=0.0, tilt_mm_per_100mm=0.0),
                 randomize=RandomizeConfig(enabled=False), render_camera=False)


def _width_mm(ink: np.ndarray, density: float = 0.95) -> float:
    """Mean ink width (mm) of a horizontal stroke over x = 60..140 px (area / length)."""
    return float(ink[:, 60:140].sum(axis=0).mean()) / density / PPM


def _execute(cfg: SimConfig, plan, seed: int = 0):
    ex = SimExecutor(cfg)
    ex.reset(np.random.default_rng(seed))
    return ex.execute(plan, np.random.default_rng(seed + 1))


def test_end_offset_and_lag_grow_with_depth() -> None:
    offsets, lags = [], []
    for z in (-0.3, -0.9, -1.5):
        e = _execute(FLAT, plan_of([line(0, (20, 100), (180, 100), z)]))
        offsets.append(e.info["end_offset_px"][0])
        tip, hold = e.info["tip_paths_px"][0], e.info["holder_paths_px"][0]
        mid = len(hold) // 2
        lags.append(float(np.linalg.norm(hold[mid] - tip[mid])))
    assert offsets[0] < offsets[1] < offsets[2]
    assert lags[0] < lags[1] < lags[2]
    # a few pixels at the thesis's depths, and the tip trails more while moving than at rest
    assert 2.0 < offsets[1] < 12.0
    assert all(lag > off for lag, off in zip(lags, offsets))


def test_lag_grows_with_speed_and_settles_after_a_delay() -> None:
    p = BrushParams.from_config(BrushConfig())
    lags = []
    for feed in (10.0, 40.0):
        dt = 0.3 / feed
        hold = np.stack([np.arange(0, 60, 0.3), np.zeros(200)], axis=1)
        tip = simulate_fast([hold], [np.full(200, 1.0)], p, dt, settle_steps=1)[0]
        lags.append(hold[150, 0] - tip[150, 0])
        # the lag builds up over time, not at once (bristle elasticity, §5.1)
        lag_t = hold[:150, 0] - tip[:150, 0]
        assert lag_t[2] < 0.5 * lag_t[-1]
        assert abs(lag_t[-1] - p.steady_lag_mm(1.0, feed)) < 0.05 * lag_t[-1]
    assert lags[1] > lags[0]


def test_pymunk_engine_agrees_with_fast_engine() -> None:
    p = BrushParams.from_config(BrushConfig())
    dt = 0.3 / p.feed_mm_s
    # an L-shaped path: lag on the straight, corner cutting, stop short at the end
    a = np.stack([np.arange(0, 20, 0.3), np.zeros(67)], axis=1)
    b = np.stack([np.full(50, a[-1, 0]), np.arange(1, 51) * 0.3], axis=1)
    hold = np.vstack([a, b])
    depth = np.full(len(hold), 1.0)
    fast = simulate_fast([hold], [depth], p, dt, 10)[0]
    ref = simulate_pymunk([hold], [depth], p, dt, 10)[0]
    assert np.max(np.linalg.norm(fast - ref, axis=1)) < 0.15 * p.steady_lag_mm(1.0, p.feed_mm_s)
    # the tip cuts the corner: it never reaches the commanded corner point
    assert np.min(np.linalg.norm(fast - a[-1], axis=1)) > 0.3


def test_width_grows_with_depth() -> None:
    widths = []
    for z in (-0.3, -0.9, -1.5, -2.1):
        e = _execute(FLAT, plan_of([line(0, (20, 100), (180, 100), z)]))
        widths.append(_width_mm(e.ink))
    assert all(b > a for a, b in zip(widths, widths[1:])), widths
    # the thesis drawing's 1.2–1.8 mm lines are reached around z = −0.9 … −1.8 mm
    assert 0.9 < widths[1] < 1.6 and 1.3 < widths[2] < 2.2, widths


def _components(ink: np.ndarray) -> int:
    return int(ndimage.label(ink > 0.5)[1])


def test_t_junction_opens_when_drawn_toward_and_elongation_closes_it() -> None:
    through = line(0, (20, 60), (180, 60), -1.2)
    toward = line(1, (100, 180), (100, 60), -1.2)  # ends on the through-stroke's centreline
    away = toward.reversed()  # starts there instead
    strong = replace(FLAT, brush=STRONG_OFFSET)
    assert _components(_execute(strong, plan_of([through, toward])).ink) == 2
    assert _components(_execute(strong, plan_of([through, away])).ink) == 1
    # the thesis's correction: elongate the open end along its outward tangent, 3 px a time
    plan = plan_of([through, toward])
    needed = None
    for k in range(1, 5):
        plan.elongate(1, "end", 3.0)
        if _components(_execute(strong, plan).ink) == 1:
            needed = k
            break
    assert needed is not None and 1 <= needed <= 3, needed


def test_z0_breaks_the_trace_on_uneven_paper_and_pressing_fills_it() -> None:
    uneven = replace(FLAT, paper=PaperConfig())  # default unevenness
    plan_0 = plan_of([line(0, (10, 100), (490, 100), 0.0)], shape=(200, 500))
    plan_d = plan_of([line(0, (10, 100), (490, 100), -0.9)], shape=(200, 500))
    row_0 = _execute(uneven, plan_0, seed=3).ink[95:106, 10:480].max(axis=0) > 0.3
    row_d = _execute(uneven, plan_d, seed=3).ink[95:106, 10:480].max(axis=0) > 0.3
    gaps_0 = int(ndimage.label(~row_0)[1])
    assert gaps_0 >= 1 and row_0.mean() < 0.9  # broken at z = 0
    # filled in when pressing deeper (past the pen-down ramp, where a stroke's ink begins)
    ramp_px = int(np.ceil(uneven.brush.descent_mm * PPM))
    assert row_d[ramp_px:].all()
    # and on flat paper z = 0 is just touching everywhere: a thin but unbroken trace
    row_flat = _execute(FLAT, plan_0).ink[95:106, 10:480].max(axis=0) > 0.3
    assert row_flat[30:-30].all()


def test_brush_rotation_and_pitch_change_the_footprint() -> None:
    flat_tuft = replace(FLAT, brush=replace(FLAT.brush, tuft_aspect=2.0))
    s = line(0, (20, 100), (180, 100), -1.0)
    along = replace(s, rotation_deg=np.zeros(len(s.points)))
    across = replace(s, rotation_deg=np.full(len(s.points), 90.0))
    w_along = _width_mm(_execute(flat_tuft, plan_of([along])).ink)
    w_across = _width_mm(_execute(flat_tuft, plan_of([across])).ink)
    assert w_across > 1.4 * w_along
    pitched = replace(s, rotation_deg=np.full(len(s.points), 90.0),
                      pitch_deg=np.full(len(s.points), 45.0))
    w_pitched = _width_mm(_execute(FLAT, plan_of([pitched])).ink)
    w_upright = _width_mm(_execute(FLAT, plan_of([s])).ink)
    assert w_pitched > 1.2 * w_upright


def test_executor_with_the_pymunk_engine_draws_the_same_ink() -> None:
    plan = plan_of([line(0, (20, 60), (120, 60), -1.0), line(1, (70, 140), (70, 60), -1.0)],
                   shape=(160, 140))
    # the one-body reference integrates the fast engine's equations (no hair splay)
    one_body = replace(FLAT.brush, lean_mm_per_mm=0.0, surrogate_elongation=FLAT.brush.drag_elongation,
                       surrogate_friction_x=1.0)
    fast = _execute(replace(FLAT, brush=replace(one_body, engine="fast")), plan)
    ref = _execute(replace(FLAT, brush=replace(one_body, engine="pymunk")), plan)
    a, b = fast.ink > 0.5, ref.ink > 0.5
    assert (a & b).sum() / (a | b).sum() > 0.9
    assert np.allclose(fast.info["end_offset_px"], ref.info["end_offset_px"], rtol=0.1)
