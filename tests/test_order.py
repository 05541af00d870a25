"""Stroke order: solvers against brute force, and plans that stay consistent when reordered."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from planners.extract import extract_plan
from planners.ground_truth import render
from planners.order import (
    OrderConfig,
    order_strokes,
    path_cost,
    solve_best,
    solve_ce,
    solve_preorder,
)
from planners.types import Drawing
from robodraw_core.errors import ConfigError


def _instance(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    s = rng.uniform(0, 300, (n, 2))
    a = rng.uniform(0, 2 * np.pi, n)
    e = s + np.stack([np.cos(a), np.sin(a)], axis=1) * rng.uniform(5, 60, n)[:, None]
    return s, e


def _brute(s: np.ndarray, e: np.ndarray, reverse: bool) -> float:
    n = len(s)
    flips = itertools.product([False, True], repeat=n) if reverse else [(False,) * n]
    flips = list(flips)
    return min(path_cost(s, e, np.array(p), np.array(f))
               for p in itertools.permutations(range(n)) for f in flips)


def _held_karp(s: np.ndarray, e: np.ndarray) -> float:
    """Exact open-path optimum by dynamic programming over subsets (fixed directions)."""
    n = len(s)
    d = np.linalg.norm(e[:, None, :] - s[None, :, :], axis=2)
    inf = float("inf")
    best = np.full((1 << n, n), inf)
    for i in range(n):
        best[1 << i, i] = 0.0
    for mask in range(1, 1 << n):
        row = best[mask]
        for last in range(n):
            c = row[last]
            if c == inf:
                continue
            for nxt in range(n):
                if mask & (1 << nxt):
                    continue
                m2 = mask | (1 << nxt)
                v = c + d[last, nxt]
                if v < best[m2, nxt]:
                    best[m2, nxt] = v
    return float(best[(1 << n) - 1].min())


def test_held_karp_agrees_with_enumeration() -> None:
    s, e = _instance(6, np.random.default_rng(99))
    assert _held_karp(s, e) == pytest.approx(_brute(s, e, False), rel=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_best_matches_brute_force_fixed_direction(seed: int) -> None:
    s, e = _instance(7, np.random.default_rng(seed))
    o, f = solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(0))
    assert not f.any() and sorted(o.tolist()) == list(range(7))
    assert path_cost(s, e, o, f) == pytest.approx(_brute(s, e, False), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_best_matches_brute_force_with_reversal(seed: int) -> None:
    s, e = _instance(5, np.random.default_rng(10 + seed))
    o, f = solve_best(s, e, allow_reverse=True, rng=np.random.default_rng(0))
    assert path_cost(s, e, o, f) == pytest.approx(_brute(s, e, True), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_best_local_search_matches_the_exact_optimum_on_ten_strokes(seed: int) -> None:
    # n >= 10 takes the iterated-local-search path, not the exact one
    s, e = _instance(10, np.random.default_rng(20 + seed))
    o, f = solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(1))
    assert path_cost(s, e, o, f) == pytest.approx(_held_karp(s, e), rel=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_ce_finds_the_optimum_of_small_instances(seed: int) -> None:
    s, e = _instance(6, np.random.default_rng(30 + seed))
    cfg = OrderConfig(ce_distance="plain")
    o, info = solve_ce(s, e, np.random.default_rng(seed), cfg)
    assert sorted(o.tolist()) == list(range(6)) and info["iterations"] >= 1
    assert path_cost(s, e, o) == pytest.approx(_brute(s, e, False), rel=1e-6)


def test_ce_with_the_squared_objective_minimises_eqn_3_6() -> None:
    s, e = _instance(6, np.random.default_rng(3))
    o, info = solve_ce(s, e, np.random.default_rng(0), OrderConfig(ce_distance="squared"))
    best_sq = min(path_cost(s, e, np.array(p), squared=True) for p in itertools.permutations(range(6)))
    assert path_cost(s, e, o, squared=True) == pytest.approx(best_sq, rel=1e-6)
    assert info["objective"] == pytest.approx(best_sq, rel=1e-6)


def test_best_beats_ce_and_greedy_on_a_larger_instance() -> None:
    s, e = _instance(60, np.random.default_rng(5))
    o, f = solve_best(s, e, False, np.random.default_rng(0))
    oc, _ = solve_ce(s, e, np.random.default_rng(0),
                     OrderConfig(ce_distance="plain", ce_samples=200, ce_max_iter=30))
    assert path_cost(s, e, o, f) < path_cost(s, e, oc)
    assert path_cost(s, e, o, f) < path_cost(s, e, np.arange(60))


def _grid_plan() -> tuple[Drawing, object]:
    lines = [np.array([[20, 20 + 25 * k], [180, 20 + 25 * k]], float) for k in range(5)]
    lines.append(np.array([[100, 10], [100, 130]], float))
    d = Drawing(ink=render(lines, (200, 200), 6.0) < 128)
    return d, extract_plan(d)


@pytest.mark.parametrize("method", ["preorder", "ce", "best"])
@pytest.mark.parametrize("reverse", [True, False])
def test_order_strokes_keeps_the_plan_consistent(method: str, reverse: bool) -> None:
    _, plan = _grid_plan()
    cfg = OrderConfig(ce_samples=200, ce_max_iter=20)
    out = order_strokes(plan, method, allow_reverse=reverse, rng=np.random.default_rng(0), config=cfg)
    assert sorted(s.id for s in out.strokes) == sorted(s.id for s in plan.strokes)
    if not reverse:
        for s in out.strokes:
            assert np.array_equal(s.points, plan.stroke_by_id(s.id).points)
    # every node end still names the stroke end that lies there, and the strokes agree
    for j in out.junctions:
        for sid, which in j.ends:
            s = out.stroke_by_id(sid)
            p = s.start if which == "start" else s.end
            assert np.linalg.norm(p - j.xy) < j.radius + 1.0
            assert (s.start_node if which == "start" else s.end_node) == j.id
    assert out.meta["order"]["method"] == method
    assert out.meta["order"]["pen_up_px"] == pytest.approx(out.pen_up_px(), abs=1e-3)
    assert out.meta["order"]["pen_up_mm"] == pytest.approx(out.pen_up_px() / plan.px_per_mm, abs=1e-3)
    assert plan.meta.get("order") is None  # the input plan is left alone


def test_reversed_strokes_carry_swapped_tangents_and_elongations() -> None:
    _, plan = _grid_plan()
    for s in plan.strokes:
        plan.elongate(s.id, "start", 2.0)
    out = order_strokes(plan, "best", allow_reverse=True)
    flipped = [s for s in out.strokes if not np.array_equal(s.points, plan.stroke_by_id(s.id).points)]
    assert out.meta["order"]["reversed"] == len(flipped)
    for s in flipped:
        orig = plan.stroke_by_id(s.id)
        assert np.array_equal(s.points, orig.points[::-1])
        assert np.allclose(s.outward_tangent("start"), orig.outward_tangent("end"))
        assert out.elongation_px.get((s.id, "end")) == 2.0
        assert (s.id, "start") not in out.elongation_px


def test_best_reduces_pen_up_travel_and_preorder_is_a_traversal() -> None:
    _, plan = _grid_plan()
    best = order_strokes(plan, "best")
    pre = order_strokes(plan, "preorder")
    assert best.pen_up_px() <= pre.pen_up_px() + 1e-9
    assert best.pen_up_px() < plan.pen_up_px()
    o, f = solve_preorder(plan)
    assert sorted(o.tolist()) == list(range(len(plan.strokes)))
    # the root is the top-left-most stroke end
    first = plan.strokes[o[0]]
    p = first.end if f[0] else first.start
    ends = np.array([q for s in plan.strokes for q in (s.start, s.end)])
    assert p[1] <= ends[:, 1].min() + 1e-9


def test_order_is_deterministic_for_a_seed_and_rejects_unknown_methods() -> None:
    _, plan = _grid_plan()
    a = order_strokes(plan, "best", rng=np.random.default_rng(4))
    b = order_strokes(plan, "best", rng=np.random.default_rng(4))
    assert [s.id for s in a.strokes] == [s.id for s in b.strokes]
    with pytest.raises(ConfigError, match="preorder"):
        order_strokes(plan, "tsp")


def test_single_and_empty_plans() -> None:
    s = np.array([[0.0, 0.0]])
    o, f = solve_best(s, s + 1, True)
    assert o.tolist() == [0] and f.tolist() == [False]
    o, f = solve_best(np.zeros((0, 2)), np.zeros((0, 2)), True)
    assert len(o) == 0


def test_closed_loops_start_where_the_pen_arrives() -> None:
    from planners.ground_truth import _arc

    ring = _arc(100, 100, 40, 0, 2 * np.pi, 120)
    lines = [np.array([[10, 100], [40, 100]], float), ring, np.array([[160, 100], [190, 100]], float)]
    d = Drawing(ink=render(lines, (200, 200), 6.0) < 128)
    plan = extract_plan(d)
    out = order_strokes(plan, "best", allow_reverse=True)
    loop = next(s for s in out.strokes if s.closed)
    assert np.allclose(loop.start, loop.end)
    # the loop is entered next to a line end, not at its first extracted pixel
    k = [s.id for s in out.strokes].index(loop.id)
    near = [out.strokes[k - 1].end] if k > 0 else []
    near += [out.strokes[k + 1].start] if k + 1 < len(out.strokes) else []
    assert min(np.linalg.norm(loop.start - p) for p in near) < 30
    assert out.pen_up_px() <= order_strokes(plan, "best").pen_up_px() + 1e-9
    ring_len = plan.stroke_by_id(loop.id).length_px
    assert loop.length_px == pytest.approx(ring_len, rel=1e-6)


def test_best_is_bounded_by_a_kick_count_not_a_clock() -> None:
    s, e = _instance(60, np.random.default_rng(8))
    runs = []
    for budget in (None, 3600.0):  # no cap, and a cap far beyond what the search needs
        st: dict = {}
        o, f = solve_best(s, e, True, np.random.default_rng(3), OrderConfig(time_budget_s=budget), stats=st)
        runs.append((o.tolist(), f.tolist()))
        assert st["kick_budget"] == 16 * 60 and 0 < st["kicks"] <= st["kick_budget"]
        assert st["time_capped"] is False
    assert runs[0] == runs[1]
    # fewer kicks is a different (no better) search, so the count is what decides the result
    st = {}
    solve_best(s, e, True, np.random.default_rng(3), OrderConfig(kicks_per_stroke=1.0), stats=st)
    assert st["kick_budget"] == 60 and st["kicks"] <= 60


def test_a_hit_time_cap_is_reported_in_the_plan_meta() -> None:
    # twelve separate dashes: enough strokes for the iterated local search (n >= 8)
    lines = [np.array([[20 + 40 * (k % 4), 20 + 50 * (k // 4)], [45 + 40 * (k % 4), 30 + 50 * (k // 4)]], float)
             for k in range(12)]
    plan = extract_plan(Drawing(ink=render(lines, (200, 200), 5.0) < 128))
    assert len(plan.strokes) == 12
    out = order_strokes(plan, "best", config=OrderConfig(time_budget_s=0.0))
    assert out.meta["order"].get("time_capped") == 1
    out = order_strokes(plan, "best")
    assert "time_capped" not in out.meta["order"] and out.meta["order"]["kick_budget"] > 0
