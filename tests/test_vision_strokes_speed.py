"""The stroke measures' shortcuts change nothing: the target's cross-sections and free-end
geometry cached across executions give the measures of a cold cache, and a section's pixels
read once give the corridor sampled anew."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from planners.types import DrawingPlan, Junction, Stroke, path_normals
from robodraw_env.vision import strokes as S


def _drawing(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, DrawingPlan]:
    """A few wavy strokes, a target drawn 7 px wide and an execution drawn thinner, shifted
    and broken, as a brush draws it."""
    target = np.zeros((200, 200), np.uint8)
    executed = np.zeros((200, 200), np.uint8)
    strokes = []
    for i in range(4):
        t = np.linspace(0, 1, 60)[:, None]
        p0, p1 = rng.uniform(20, 180, 2), rng.uniform(20, 180, 2)
        pts = p0 + t * (p1 - p0) + np.sin(np.pi * t) * rng.uniform(-15, 15, 2)
        strokes.append(Stroke(i, pts, z_mm=-1.0))
        cv2.polylines(target, [np.round(pts).astype(np.int32)], False, 1, 7)
        shifted = pts[5: -int(rng.integers(3, 15))] + rng.normal(0, 1.5, 2)
        cv2.polylines(executed, [np.round(shifted).astype(np.int32)], False, 1, 4)
    junctions = [Junction(0, tuple(strokes[0].points[30]), 4.0)]
    return target > 0, executed > 0, DrawingPlan((200, 200), 3.33, strokes, junctions)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cached_sections_give_the_cold_cache_measures(seed: int) -> None:
    target, executed, plan = _drawing(np.random.default_rng(seed))
    S._SECTIONS.clear()
    S._ENDS.clear()
    cold = S.measure_strokes(target, executed, plan, 7.0)
    assert S._SECTIONS and S._ENDS  # the target's side was kept
    warm = S.measure_strokes(target, executed, plan, 7.0)
    for sid, m in cold[0].items():
        w = warm[0][sid]
        assert m.to_dict() == w.to_dict()
    assert {k: (e.short_px, e.over_px) for k, e in cold[1].items()} == \
        {k: (e.short_px, e.over_px) for k, e in warm[1].items()}
    assert any(m.measured for m in cold[0].values())
    # a different execution of the same target reuses the sections and is measured anew
    other = np.roll(executed, 3, axis=1)
    moved = S.measure_strokes(target, other, plan, 7.0)
    S._SECTIONS.clear()
    S._ENDS.clear()
    again = S.measure_strokes(target, other, plan, 7.0)
    assert moved[0][0].to_dict() == again[0][0].to_dict()
    assert {k: (e.short_px, e.over_px) for k, e in moved[1].items()} == \
        {k: (e.short_px, e.over_px) for k, e in again[1].items()}
    assert moved[1] != cold[1] or moved[0] != cold[0]  # the moved execution is measured anew


@pytest.mark.parametrize("seed", range(12))
def test_section_pixels_read_once_are_the_corridor(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    path = np.cumsum(rng.normal(0.0, 0.5, (n, 2)) + [0.4, 0.1], axis=0) + 20
    mask = np.zeros((300, 300), bool)
    if seed % 3:  # ink somewhere along the path (or nowhere)
        k = int(rng.integers(0, n))
        x, y = np.round(path[k]).astype(int)
        mask[max(y - 2, 0): y + 3, max(x - 2, 0): x + 3] = True
    normals = path_normals(path, 4.0)
    got = S._any_on(mask, S._section_pixels(mask.shape, path, normals, 2.0))
    assert np.array_equal(got, S._corridor(mask, path, normals, 2.0))


@pytest.mark.parametrize("seed", [0, 1])
def test_a_warm_assessment_is_the_cold_one(seed: int) -> None:
    """The assessment's caches (the target's analysis and free-end paths, the plan's
    resampled strokes) give what a cold start gives, for every execution of the target."""
    from robodraw_env.vision import assess as A

    target, executed, plan = _drawing(np.random.default_rng(seed))
    runs = [executed, np.roll(executed, 2, axis=0), np.zeros_like(executed)]

    def cold(ex: np.ndarray) -> A.Assessment:
        A._CACHE.clear()
        A._DENSE.clear()
        S._SECTIONS.clear()
        S._ENDS.clear()
        return A.assess(target, ex, plan)

    want = [cold(ex) for ex in runs]
    A.assess(target, executed, plan)  # warm every cache on one execution
    for ex, w in zip(runs, want):
        got = A.assess(target, ex, plan)
        assert got.end_gap_px == w.end_gap_px and got.end_covered == w.end_covered
        assert got.junction_connected == w.junction_connected and got.reasons == w.reasons
        assert got.f1 == w.f1 and got.f1_tolerant == w.f1_tolerant
    assert want[0].end_gap_px != want[2].end_gap_px  # the executions differ where it counts


def test_the_lru_memo_drops_the_least_recently_used_and_makes_once() -> None:
    from robodraw_core.lru import LRU

    made: list[str] = []
    memo: LRU[str] = LRU(2)

    def make(k: str):  # noqa: ANN202
        return lambda: made.append(k) or k.upper()

    assert memo.get_or_make("a", make("a")) == "A"
    assert memo.get_or_make("b", make("b")) == "B"
    assert memo.get_or_make("a", make("a")) == "A"  # kept: not made again, and now recent
    memo.get_or_make("c", make("c"))  # full: "b", the least recently used, goes
    assert made == ["a", "b", "c"] and "a" in memo and "b" not in memo and len(memo) == 2
    memo.clear()
    assert len(memo) == 0 and not memo
    with pytest.raises(ValueError, match="maxsize"):
        LRU(0)
