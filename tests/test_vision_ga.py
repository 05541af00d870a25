"""The thesis GA: its operators as specified (§4.3) and a seeded run that lowers its objective."""

from __future__ import annotations

import numpy as np
import pytest

from robodraw_env.vision.dlt import dlt_homography
from robodraw_env.vision.ga import (
    GAConfig,
    InkObjective,
    decode,
    ga_refine,
    ga_refine_staged,
    one_point_crossover,
    ranking_fitness,
    sus,
)


def test_thesis_chromosome_lengths():
    assert GAConfig(d_r=0.5, d_min=-20, d_max=20).l_bit == 56  # Result 1
    assert GAConfig(d_r=0.2, d_min=-15, d_max=15).l_bit == 64  # Result 2
    assert GAConfig(d_r=0.5, d_min=-20, d_max=20).p_m == pytest.approx(0.0125)
    assert GAConfig(d_r=0.2, d_min=-15, d_max=15).p_m == pytest.approx(0.0109, abs=1e-4)


@pytest.mark.parametrize("gray", [False, True])
def test_decode_spans_the_range(gray):
    cfg = GAConfig(gray_code=gray)
    b = cfg.bits_per_gene
    lo = np.zeros((1, cfg.l_bit), np.int64)
    d = decode(lo, cfg)
    assert np.allclose(d, cfg.d_min)
    # the all-max code: binary 111..1, Gray 100..0
    top = [1] * b if not gray else [1] + [0] * (b - 1)
    assert np.allclose(decode(np.array([top * 8]), cfg), cfg.d_max)
    rng = np.random.default_rng(0)
    vals = decode(rng.integers(0, 2, (200, cfg.l_bit)), cfg)
    assert vals.min() >= cfg.d_min and vals.max() <= cfg.d_max
    step = (cfg.d_max - cfg.d_min) / (2 ** b - 1)
    assert step <= cfg.d_r  # resolution at least d_r


def test_ranking_fitness_eqn_4_5():
    obj = np.array([5.0, 1.0, 3.0, 9.0])
    f = ranking_fitness(obj, 2.0)
    assert f[1] == pytest.approx(2.0) and f[3] == pytest.approx(0.0)  # best PRS, worst 2 - PRS
    f = ranking_fitness(obj, 1.5)
    assert f[1] == pytest.approx(1.5) and f[3] == pytest.approx(0.5)
    assert f.sum() == pytest.approx(len(obj))  # linear ranking keeps the mean at 1


def test_sus_is_proportional_with_low_spread():
    rng = np.random.default_rng(0)
    fit = np.array([4.0, 2.0, 1.0, 1.0])
    idx = sus(fit, 8, rng)
    counts = np.bincount(idx, minlength=4)
    assert counts.tolist() == [4, 2, 1, 1]  # SUS: exactly the expected counts here


def test_crossover_keeps_genes_and_swaps_tails():
    rng = np.random.default_rng(1)
    a = np.zeros((2, 20), np.int64)
    a[1] = 1
    out = one_point_crossover(a, 1.0, rng)
    assert (out.sum(axis=0) == 1).all()  # each locus keeps one 0 and one 1
    cut = int(np.argmax(out[0] != 0))
    assert cut > 0 and (out[0, cut:] == 1).all() and (out[0, :cut] == 0).all()
    assert (one_point_crossover(a, 0.0, rng) == a).all()


def _scene(rng: np.random.Generator):
    """A line drawing seen through a known homography (as a bool camera mask)."""
    import cv2

    ref = np.zeros((200, 200), np.uint8)
    for _ in range(8):
        p = rng.uniform(20, 180, (2, 2)).astype(int)
        cv2.line(ref, tuple(map(int, p[0])), tuple(map(int, p[1])), 1, 5)
    ref = ref.astype(bool)
    corners = np.array([[0, 0], [200, 0], [200, 200], [0, 200.0]])
    true_cap = corners * 0.9 + [[30, 20], [20, 25], [10, 40], [35, 30]]
    H = dlt_homography(true_cap, corners)
    cap = cv2.warpPerspective(ref.astype(np.uint8) * 255, np.linalg.inv(H), (240, 240)) > 127
    return ref, cap, corners, true_cap


def test_seeded_run_lowers_the_objective_monotonically():
    rng = np.random.default_rng(7)
    ref, cap, corners, true_cap = _scene(rng)
    rough = true_cap + rng.uniform(-8, 8, (4, 2))
    obj = InkObjective(cap, ref, rng, max_points=3000)
    cfg = GAConfig(d_min=-10, d_max=10, d_r=0.25, n_ind=40, n_gen=40)
    res = ga_refine(rough, corners, obj, cfg, np.random.default_rng(3))
    assert np.all(np.diff(res.history) <= 0)  # fitness-based reinsertion never loses the best
    assert res.history[-1] < res.history[0] and res.cost < 0.5 * res.initial_cost
    staged = ga_refine_staged(rough, corners, obj, GAConfig(d_min=-10, d_max=10, d_r=0.25, n_ind=40,
                                                            n_gen=40, extra_stages=2),
                              np.random.default_rng(3))
    assert np.all(np.diff(staged.history) <= 0) and staged.cost <= res.cost + 1e-9
    # the truth scores (about) as well as the GA's best: the objective measures alignment
    truth = float(obj(dlt_homography(true_cap, corners)[None])[0])
    assert truth < 0.5 * res.initial_cost


def test_thesis_objective_rewards_shrinking_and_symmetric_does_not():
    rng = np.random.default_rng(8)
    ref, cap, corners, true_cap = _scene(rng)
    H = dlt_homography(true_cap, corners)
    # shrink the rectified drawing 50x about the image centre: almost no executed ink is left
    # outside the original (O_r -> 0) while the original is left uncovered (docs/thesis-errata.md §3)
    s = 0.02
    shrink = np.array([[s, 0, 100 * (1 - s)], [0, s, 100 * (1 - s)], [0, 0, 1.0]])
    thesis = InkObjective(cap, ref, rng, objective="thesis")
    sym = InkObjective(cap, ref, rng, objective="symmetric")
    assert thesis((shrink @ H)[None])[0] < thesis(H[None])[0]
    assert sym((shrink @ H)[None])[0] > 10 * sym(H[None])[0]


def test_chamfer_objective_is_lowest_near_the_truth():
    rng = np.random.default_rng(9)
    ref, cap, corners, true_cap = _scene(rng)
    obj = InkObjective(cap, ref, rng, objective="chamfer")
    shifts = np.array([0.0, 1.0, 3.0, 8.0])
    H = np.stack([dlt_homography(true_cap + s, corners) for s in shifts])
    vals = obj(H)
    assert np.all(np.diff(vals) > 0)  # grows with the misalignment, smoothly
    assert vals[0] < 1.0  # px: near zero at the truth
