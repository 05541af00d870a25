"""The compiled ``best`` order solver is the Python one: the same order, flips, cost, kicks and
generator state, exactly (no tolerance: both add, subtract, multiply and take square roots
only, all correctly rounded), for every size from 2 strokes up, with and without reversal,
through restarts and both kinds of kick, on ties and on real extracted drawings."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners.extract import extract_plan
from planners.order import OrderConfig, order_strokes, path_cost, solve_best
from planners.order_best import order_engine
from planners.order_travel import greedy_order, stroke_ends
from robodraw_env.corpus import drawing_by_id

pytest.importorskip("numba")

# restarts early and often: the restart path runs, not only the kicks
RESTLESS = OrderConfig(kicks_per_stroke=6.0, stall_kicks_per_stroke=1, max_stall_kicks=40,
                       restarts_without_gain=4)


def _instance(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    s = rng.uniform(0, 300, (n, 2))
    a = rng.uniform(0, 2 * np.pi, n)
    e = s + np.stack([np.cos(a), np.sin(a)], axis=1) * rng.uniform(5, 60, n)[:, None]
    return s, e


def _lattice(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Equal dashes on a grid: many equal distances, so every tie-break shows."""
    k = np.arange(n)
    s = np.stack([20.0 * (k % 6), 20.0 * (k // 6)], axis=1)
    return s, s + (10.0, 0.0)


def _run(s: np.ndarray, e: np.ndarray, reverse: bool, seed: int, cfg: OrderConfig | None,
         engine: str) -> tuple:
    rng = np.random.default_rng(seed)
    st: dict = {}
    o, f = solve_best(s, e, reverse, rng, cfg, stats=st, engine=engine)
    assert o.dtype == np.int64 and f.dtype == bool
    return (o.tolist(), f.tolist(), path_cost(s, e, o, f), st, rng.bit_generator.state)


def _same(s: np.ndarray, e: np.ndarray, reverse: bool, seed: int,
          cfg: OrderConfig | None = None) -> None:
    ref = _run(s, e, reverse, seed, cfg, "python")
    got = _run(s, e, reverse, seed, cfg, "compiled")
    assert got == ref  # order, flips, cost (==, not approx), stats, rng state


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("n", [*range(2, 26), 31, 40, 47])
def test_same_result_for_every_small_size(n: int, reverse: bool) -> None:
    for seed in range(2 if n < 30 else 1):
        _same(*_instance(n, np.random.default_rng(100 * n + seed)), reverse, seed)


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("n", [12, 33, 64, 90, 91, 92, 120, 250])
def test_same_result_through_restarts_and_both_kinds_of_kick(n: int, reverse: bool) -> None:
    # 90 strokes and fewer: kicks drawn by rng.choice; 91 and more: by rng.integers
    cfg = RESTLESS if n < 200 else replace(RESTLESS, kicks_per_stroke=2.0)
    _same(*_instance(n, np.random.default_rng(n)), reverse, 7, cfg)


@pytest.mark.parametrize("reverse", [False, True])
def test_same_result_on_ties(reverse: bool) -> None:
    for n in (9, 10, 18, 36):
        _same(*_lattice(n), reverse, 3)
    _same(*_lattice(40), reverse, 1, RESTLESS)


def test_same_result_on_extracted_drawings() -> None:
    for k in range(6):
        plan = extract_plan(drawing_by_id(k))
        s, e = stroke_ends(plan.strokes)
        for reverse in (False, True):
            _same(s, e, reverse, k)


def test_same_plan_through_order_strokes() -> None:
    plan = extract_plan(drawing_by_id(2))
    a = order_strokes(plan, "best", rng=np.random.default_rng(5))
    b = order_strokes(plan, "best", rng=np.random.default_rng(5), config=OrderConfig(
        time_budget_s=3600.0))  # a time cap runs the Python engine
    assert [s.id for s in a.strokes] == [s.id for s in b.strokes]
    assert [s.start.tolist() for s in a.strokes] == [s.start.tolist() for s in b.strokes]
    assert a.meta["order"]["pen_up_px"] == b.meta["order"]["pen_up_px"]


def test_kick_draws_are_numpys() -> None:
    # the kernel's own bounded draws and 3-of-m choice against the Generator's, and the
    # generator states after them (ranges up to 2^31 - 1, where Lemire's rejection repeats)
    from planners.order_kernel import _bounded, _choice3

    ranges = (0, 1, 2, 5, 29, 89, 1000, 2**31 - 1, 2**31 - 3, 3 * 2**29)
    for seed in range(40):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        a.integers(0, 7), b.integers(0, 7)  # start off a half-used 64-bit output
        for r in ranges:
            assert int(a.integers(0, r + 1)) == _bounded(b, r)
        for m in (4, 5, 11, 91, 5000):
            assert np.sort(a.choice(np.arange(1, m), size=3, replace=False)).tolist() == \
                list(_choice3(b, m))
        assert a.bit_generator.state == b.bit_generator.state


def test_compiled_greedy_start_is_the_reference() -> None:
    from planners.order_kernel import greedy_order as greedy_compiled

    for n in (2, 5, 30):
        s, e = _instance(n, np.random.default_rng(n))
        for reverse in (False, True):
            for first in (0, n - 1):
                a, b = greedy_order(s, e, reverse, first), greedy_compiled(s, e, reverse, first)
                assert a[0].tolist() == b[0].tolist() and a[1].tolist() == b[1].tolist()


def test_compiled_result_is_deterministic() -> None:
    s, e = _instance(80, np.random.default_rng(11))
    runs = [_run(s, e, True, 4, None, "compiled") for _ in range(3)]
    assert runs[0] == runs[1] == runs[2]


def test_engine_choice(monkeypatch: pytest.MonkeyPatch) -> None:
    assert order_engine() == "compiled"
    monkeypatch.setenv("ROBODRAW_ORDER_ENGINE", "python")
    assert order_engine() == "python" and order_engine("compiled") == "compiled"
    with pytest.raises(ValueError):
        order_engine("fortran")
