"""GA stroke generation (thesis chapter 6): operators, monotone best objective, recovery."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from planners.brush_templates import BrushLibrary, fill_stamps
from planners.stroke_config import StrokeGAConfig, load_stroke_config
from planners.stroke_ga import generate_stroke
from planners.stroke_ga_ops import crossover_mp, ranking, sus
from planners.stroke_groups import catmull_rom_basis, control_groups
from planners.stroke_plan import results_to_plan
from planners.stroke_problem import GeneCoding
from planners.stroke_result import iou
from planners.types import DrawingPlan
from robodraw_core.errors import InputError

FAST = StrokeGAConfig(n_ind=30, n_gen=25, refine_rounds=8, ga_max_side_px=96,
                      refine_max_side_px=200)


def known_stroke(kind: str = "circular_spray") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A stroke painted by the template model itself along a known curve and pressure."""
    lib = BrushLibrary(kind, max_size_px=40.0)
    t = np.linspace(0, 1, 200)[:, None]
    a, c, b = np.array([30.0, 40.0]), np.array([100.0, 20.0]), np.array([170.0, 90.0])
    pts = (1 - t) ** 2 * a + 2 * t * (1 - t) * c + t**2 * b
    d = np.gradient(pts, axis=0)
    ang = np.arctan2(d[:, 1], d[:, 0])
    pres = 30.0 - 22.0 * t[:, 0]  # pressed at the start, lifting towards the end
    mask = fill_stamps(np.zeros((130, 200), np.uint8), lib.polygons(pts, ang, pres)).astype(bool)
    return mask, pts, pres


def test_coding_round_trip_and_length() -> None:
    coding = GeneCoding.build([5, 1, 9, 4], n_pressure=20, n_levels=50)
    # Eqn 5.4: sum ceil(log2 n_cp_i) + n * ceil(log2(pres_max - pres_min + 1))
    assert coding.l_bit == 3 + 0 + 4 + 2 + 20 * 6
    rng = np.random.default_rng(0)
    for _ in range(20):
        idx = np.array([rng.integers(0, s) for s in (5, 1, 9, 4)])
        lev = rng.integers(0, 50, 20)
        di, dl = coding.decode(coding.encode(idx, lev)[None])
        assert (di[0] == idx).all() and (dl[0] == lev).all()
    # every bit string decodes inside the groups and the pressure range
    di, dl = coding.decode(rng.integers(0, 2, (200, coding.l_bit)))
    assert (di >= 0).all() and (di < np.array([5, 1, 9, 4])).all()
    assert dl.min() >= 0 and dl.max() <= 49


def test_ranking_and_sus_favour_low_objectives() -> None:
    obj = np.array([5.0, 1.0, 3.0, 9.0])
    fit = ranking(obj, 2.0)
    assert fit[1] == pytest.approx(2.0) and fit[3] == pytest.approx(0.0)
    counts = np.bincount(sus(fit, 400, np.random.default_rng(1)), minlength=4)
    # SUS gives each individual floor/ceil of its expected share
    expected = 400 * fit / fit.sum()
    assert (np.abs(counts - expected) <= 1).all()


def test_crossover_only_exchanges_bits_between_partners() -> None:
    rng = np.random.default_rng(2)
    pop = rng.integers(0, 2, (10, 64), dtype=np.uint8)
    out = crossover_mp(pop, 1.0, 3, rng)
    assert (out[0::2] + out[1::2] == pop[0::2] + pop[1::2]).all()
    assert (out != pop).any()
    assert (crossover_mp(pop, 0.0, 3, rng) == pop).all()


def test_best_objective_never_worsens_across_generations() -> None:
    mask, _, _ = known_stroke()
    cfg = dataclasses.replace(FAST, refine_rounds=0, seed_fraction=0.0)  # the thesis's random start
    r = generate_stroke(mask, cfg, np.random.default_rng(5))
    h = r.history
    assert len(h) == cfg.n_gen + 1
    assert (np.diff(h) <= 1e-9).all()
    assert h[-1] < 0.8 * h[0]  # and it does improve


def test_synthetic_stroke_is_recovered() -> None:
    mask, pts, pres = known_stroke()
    r = generate_stroke(mask, FAST, np.random.default_rng(0), start_hint=pts[0])
    assert r.iou >= 0.9
    assert iou(r.ink, mask) == pytest.approx(r.iou)
    # one executable trajectory: start and end near the true ones, pressure falling
    assert np.linalg.norm(r.points[0] - pts[0]) < 12 and np.linalg.norm(r.points[-1] - pts[-1]) < 12
    assert r.width_px[: 40].mean() > r.width_px[-40:].mean() + 5
    # depth follows width: a wider footprint is pressed deeper (z <= 0)
    assert (r.z_mm <= 0).all() and r.z_mm[:40].mean() < r.z_mm[-40:].mean()
    assert r.image.shape == mask.shape and r.image.dtype == np.uint8
    assert r.image[mask & r.ink].max() < 128 and r.image[~mask & ~r.ink].min() > 100


def test_same_seed_same_result() -> None:
    mask, _, _ = known_stroke("water_drop")
    cfg = dataclasses.replace(FAST, template="water_drop", n_gen=8, refine_rounds=2)
    a = generate_stroke(mask, cfg, np.random.default_rng(7))
    b = generate_stroke(mask, cfg, np.random.default_rng(7))
    assert np.array_equal(a.points, b.points) and np.array_equal(a.history, b.history)


def test_groups_follow_the_stroke() -> None:
    mask, pts, _ = known_stroke()
    g = control_groups(mask, inv=3.0, start_hint=pts[0])
    assert np.linalg.norm(g.spine[0] - pts[0]) < np.linalg.norm(g.spine[-1] - pts[0])
    seeds = np.array([p[i] for p, i in zip(g.points, g.seed)])
    xi, yi = np.rint(seeds[:, 0]).astype(int), np.rint(seeds[:, 1]).astype(int)
    assert mask[yi, xi].all()  # the seed control points lie in the ink
    assert all(len(p) >= 1 for p in g.points) and 4 <= g.m <= 23
    # Catmull-Rom weights sum to one and the curve passes through its end points
    b = catmull_rom_basis(50, g.m)
    assert np.allclose(b.sum(axis=1), 1.0)
    assert b[0, 0] == pytest.approx(1) and b[-1, -1] == pytest.approx(1)


def test_results_become_an_executable_plan() -> None:
    mask, pts, _ = known_stroke()
    r = generate_stroke(mask, dataclasses.replace(FAST, n_gen=3, refine_rounds=0),
                        np.random.default_rng(0))
    plan = results_to_plan([r, r], mask.shape, px_per_mm=5.0)
    assert [s.id for s in plan.strokes] == [0, 1]
    assert [j.kind for j in plan.junctions] == ["free_end"] * 4
    traj = plan.trajectories()
    assert np.allclose(traj[0].z_mm, r.z_mm) and traj[0].rotation_deg is not None
    back = DrawingPlan.from_dict(plan.to_dict())
    assert np.allclose(back.strokes[1].z_per_point(), r.z_mm, atol=1e-4)


def test_bad_masks_are_input_errors() -> None:
    with pytest.raises(InputError, match="ink pixels"):
        generate_stroke(np.zeros((20, 20), bool), FAST)
    with pytest.raises(InputError, match="2-D"):
        generate_stroke(np.ones((3, 4, 5), bool), FAST)


def test_excursion_presses_into_the_shoulder_of_a_turn() -> None:
    # 横折: a horizontal then a vertical bar, pressed into a bulging shoulder at the turn
    m = np.zeros((160, 180), bool)
    m[20:50, 20:150] = True
    m[20:140, 120:150] = True
    yy, xx = np.mgrid[:160, :180]
    m |= (xx - 150) ** 2 + (yy - 20) ** 2 <= 14**2
    corner = np.array([156.0, 12.0])
    plain = control_groups(m, inv=2.0, start_hint=(20, 35), spur_min=0.0)
    visit = control_groups(m, inv=2.0, start_hint=(20, 35), spur_min=0.6)
    d_plain = np.linalg.norm(plain.spine - corner, axis=1).min()
    d_visit = np.linalg.norm(visit.spine - corner, axis=1).min()
    assert d_visit < d_plain - 5
    # and the whole plan gets better for it
    cfg = dataclasses.replace(FAST, n_gen=15)
    r0 = generate_stroke(m, dataclasses.replace(cfg, excursion_min=0.0), np.random.default_rng(0),
                         (20, 35))
    r1 = generate_stroke(m, dataclasses.replace(cfg, excursion_min=0.6), np.random.default_rng(0),
                         (20, 35))
    assert r1.iou > r0.iou


def test_config_checks() -> None:
    from robodraw_core.errors import ConfigError

    with pytest.raises(ConfigError, match="R1 \\+ R2 = 1"):
        StrokeGAConfig(regions=(0.35, 0.5, 0.85))
    with pytest.raises(ConfigError, match="n_gen"):
        load_stroke_config(None, {"n_gen": -3})
    with pytest.raises(ConfigError, match="template"):
        load_stroke_config(None, {"template": "sponge"})
