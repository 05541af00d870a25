"""The compiled tuft is pymunk's tuft: the same node paths, stroke for stroke, for every chain
length, with and without the bend limit, with strokes leaving the space at different times
(which reorders Chipmunk's constraint array), and the same executions through the sim."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig, SimConfig
from robodraw_env.sim.tuft import simulate_tuft, tuft_engine

pytest.importorskip("numba")

# agreement with pymunk: exact on the machines this was written on; 1e-9 mm leaves room for
# a libm that rounds one ulp differently
ATOL_MM = 1e-9


def _strokes(rng: np.random.Generator, n: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Wandering strokes of different lengths (so they leave the space at different samples),
    pressed from above the paper to deep enough that every node touches, and lifted."""
    holders, depths = [], []
    for _ in range(n):
        length = int(rng.integers(30, 160))
        heading = rng.uniform(0, 2 * np.pi)
        step = rng.normal(0.0, 0.25, (length, 2)) + 0.3 * np.array([np.cos(heading), np.sin(heading)])
        holders.append(np.cumsum(step, axis=0) + rng.uniform(0, 80, 2))
        d = np.linspace(-0.3, 2.0, length) + rng.normal(0.0, 0.1, length)
        d[-length // 6:] = -0.5  # lifted before the end: no friction, free swing
        depths.append(d)
    return holders, depths


def _max_diff(a: list[np.ndarray], b: list[np.ndarray]) -> float:
    assert [x.shape for x in a] == [y.shape for y in b]
    return max(float(np.abs(x - y).max()) for x, y in zip(a, b))


@pytest.mark.parametrize("segments,bend_max", [(3, 3.7), (1, 0.0), (2, 3.7), (6, 0.0), (6, 1.0)])
def test_compiled_tuft_gives_pymunk_node_paths(segments: int, bend_max: float) -> None:
    p = replace(BrushParams.from_config(BrushConfig()), segments=segments, bend_max_mm=bend_max)
    rng = np.random.default_rng(segments * 10 + int(bend_max))
    holders, depths = _strokes(rng, 7)
    lean = [rng.normal(0.0, 0.2, (len(h), 2)) for h in holders]
    ref = simulate_tuft(holders, depths, p, 0.015, 4, lean, engine="pymunk")
    got = simulate_tuft(holders, depths, p, 0.015, 4, lean, engine="compiled")
    assert _max_diff(ref.nodes, got.nodes) <= ATOL_MM
    for x, y in zip(ref.contact, got.contact):
        np.testing.assert_array_equal(x, y)
    # the brush moved and bent: the comparison is not of chains at rest
    lag = max(float(np.abs(n[: len(h), -1] - h).max()) for n, h in zip(got.nodes, holders))
    assert lag > 0.05


def test_compiled_tuft_follows_the_substep_count() -> None:
    p = BrushParams.from_config(BrushConfig())
    holders, depths = _strokes(np.random.default_rng(3), 3)
    for sub in (1, 3, 17):
        ref = simulate_tuft(holders, depths, p, 0.02, 2, substeps=sub, engine="pymunk")
        got = simulate_tuft(holders, depths, p, 0.02, 2, substeps=sub, engine="compiled")
        assert _max_diff(ref.nodes, got.nodes) <= ATOL_MM


def test_tuft_engine_names(monkeypatch: pytest.MonkeyPatch) -> None:
    assert tuft_engine("auto") == "compiled"
    assert tuft_engine("pymunk") == "pymunk"
    monkeypatch.setenv("ROBODRAW_TUFT_ENGINE", "pymunk")
    assert tuft_engine("auto") == "pymunk"
    with pytest.raises(ValueError, match="expected 'auto', 'compiled' or 'pymunk', got 'chipmunk'"):
        tuft_engine("chipmunk")


def test_an_execution_is_the_same_with_either_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    """A plan drawn by the sim executor (tuft, ink, camera, a randomised brush and paper):
    the same ink and the same photograph from either engine."""
    from robodraw_env.sim.sim_executor import SimExecutor
    from tests.sim_helpers import random_plan

    plan = random_plan(np.random.default_rng(0), n=8, size=300)
    runs = {}
    for engine in ("pymunk", "compiled"):
        monkeypatch.setenv("ROBODRAW_TUFT_ENGINE", engine)
        ex = SimExecutor(SimConfig())
        ex.reset(np.random.default_rng(3))
        runs[engine] = ex.execute(plan, np.random.default_rng(4))
    assert SimConfig().brush.engine == "tuft"
    np.testing.assert_array_equal(runs["pymunk"].ink, runs["compiled"].ink)
    np.testing.assert_array_equal(runs["pymunk"].captured, runs["compiled"].captured)
    assert runs["compiled"].ink.max() > 0.5  # something was drawn
