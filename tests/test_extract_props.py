"""Property tests: Bezier end tangents (thesis §3.4) and the reconnection rule (Eqn 3.5)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.bezier import bezier_derivative, bezier_points, end_tangent, fit_bezier
from planners.reconnect import cross_angle_matrix, mutual_best_pairs


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def _raster_line(theta: float, length: float, offset: tuple[float, float]) -> np.ndarray:
    """8-connected pixel chain of a digital straight line (what a skeleton gives)."""
    d = np.array([np.cos(theta), np.sin(theta)])
    n = int(np.ceil(length / max(abs(d[0]), abs(d[1]))))
    t = np.arange(n + 1) * max(abs(d[0]), abs(d[1]))
    pts = np.round(np.asarray(offset) + t[:, None] * d / max(abs(d[0]), abs(d[1]))
                   * max(abs(d[0]), abs(d[1])))
    return pts


@settings(max_examples=150, deadline=None)
@given(theta=st.floats(0, 2 * np.pi), length=st.floats(28, 45),
       ox=st.floats(0, 1), oy=st.floats(0, 1))
def test_tangent_of_a_rasterised_line_is_within_6_5_degrees(theta: float, length: float,
                                                            ox: float, oy: float) -> None:
    # 28 px is the default window for an 8 px line; the worst digital staircase measured
    # there is 5.9°, the median about 1°
    pts = _raster_line(theta, length, (50 + ox, 50 + oy))
    t = end_tangent(pts)
    assert t is not None and abs(np.linalg.norm(t) - 1) < 1e-9
    # the chain runs along +d from its first point, so the outward tangent there is -d
    assert _angle(t, -np.array([np.cos(theta), np.sin(theta)])) < 6.5


def test_tangent_error_is_small_on_average_and_beats_raw_pixel_slopes() -> None:
    errs, raw = [], []
    for theta in np.linspace(0, np.pi, 97):
        d = np.array([np.cos(theta), np.sin(theta)])
        pts = _raster_line(theta, 30, (50.3, 50.7))
        errs.append(_angle(end_tangent(pts), -d))
        k = 2  # the smoothed pixel slope (y[i+k] - y[i-k]) / (x[i+k] - x[i-k]) at the end
        r = pts[0] - pts[k]
        raw.append(_angle(r / np.linalg.norm(r), -d))
    assert np.median(errs) < 1.5 and np.median(errs) < np.median(raw)
    assert np.max(errs) < np.max(raw)


@settings(max_examples=100, deadline=None)
@given(radius=st.floats(40, 200), a0=st.floats(0, 2 * np.pi), ccw=st.booleans())
def test_tangent_of_a_rasterised_arc_follows_the_curve(radius: float, a0: float, ccw: bool) -> None:
    sgn = 1.0 if ccw else -1.0
    t = a0 + sgn * np.linspace(0, 30.0 / radius, 60)
    pts = np.round(np.stack([radius * np.cos(t), radius * np.sin(t)], axis=1) + 300)
    pts = pts[np.r_[True, np.any(np.diff(pts, axis=0) != 0, axis=1)]]
    true_out = -sgn * np.array([-np.sin(a0), np.cos(a0)])
    est = end_tangent(pts)
    chord = (pts[0] - pts[-1]) / np.linalg.norm(pts[0] - pts[-1])
    assert est is not None
    assert _angle(est, true_out) < 7.0  # worst measured on this grid: 6.1°
    # no worse than the chord over the same window, which lags by half the arc angle (the
    # two can be the same pixel direction: radius 139.5, a0 6.1875 gives both (0, -1))
    if 30.0 / radius > np.radians(10):
        assert _angle(est, true_out) <= _angle(chord, true_out) + 1e-9


@settings(max_examples=60, deadline=None)
@given(ctrl=st.lists(st.tuples(st.floats(-100, 100), st.floats(-100, 100)), min_size=3, max_size=6))
def test_bernstein_form_interpolates_ends_and_derivative_matches_finite_difference(ctrl) -> None:
    c = np.array(ctrl, dtype=float)
    ends = bezier_points(c, np.array([0.0, 1.0]))
    assert np.allclose(ends, c[[0, -1]])
    u = np.array([0.3])
    h = 1e-6
    fd = (bezier_points(c, u + h) - bezier_points(c, u - h)) / (2 * h)
    assert np.allclose(bezier_derivative(c, u), fd, atol=1e-3)


def test_fit_follows_a_quadratic_curve_closely() -> None:
    c = np.array([[0.0, 0.0], [10.0, 20.0], [30.0, 0.0]])
    pts = bezier_points(c, np.linspace(0, 1, 40))
    dense = bezier_points(fit_bezier(pts, 2), np.linspace(0, 1, 2000))
    # geometric error: distance of each sample to the fitted curve
    d = np.linalg.norm(pts[:, None, :] - dense[None, :, :], axis=2).min(axis=1)
    assert d.max() < 1.2 and np.median(d) < 0.4  # chord-length u is not the curve's own u
    pinned = fit_bezier(pts, 2, pin_ends=True)
    assert np.allclose(pinned[[0, -1]], c[[0, -1]])


unit = st.floats(0, 2 * np.pi).map(lambda a: np.array([np.cos(a), np.sin(a)]))


@settings(max_examples=200, deadline=None)
@given(tans=st.lists(unit, min_size=2, max_size=7), thre=st.floats(1, 90))
def test_pairs_are_mutual_best_below_threshold_and_disjoint(tans, thre) -> None:
    t = np.stack(tans)
    ang = cross_angle_matrix(t)
    assert np.allclose(ang[np.isfinite(ang)], ang.T[np.isfinite(ang.T)])
    pairs = mutual_best_pairs(ang, thre, repeat=False)
    used = [i for p in pairs for i in p]
    assert len(used) == len(set(used))
    for i, j in pairs:
        assert ang[i, j] < thre
        assert ang[i, j] <= ang[i].min() + 1e-12 and ang[i, j] <= ang[:, j].min() + 1e-12
    # repeated pairing only adds pairs among the ends left over
    more = mutual_best_pairs(ang, thre, repeat=True)
    assert set(pairs) <= set(more)


@settings(max_examples=100, deadline=None)
@given(a=st.floats(0, 2 * np.pi), b=st.floats(0, 2 * np.pi), bend=st.floats(0, 8),
       perm_seed=st.integers(0, 1000))
def test_a_straight_cross_always_reconnects_and_order_does_not_matter(a, b, bend, perm_seed) -> None:
    # two lines crossing at least 30° apart, each arm bent by < 8°: the thesis's 10° pairs them
    if abs(np.cos(a - b)) > np.cos(np.radians(30)):
        b = a + np.radians(60)
    arms = [a, a + np.pi + np.radians(bend), b, b + np.pi - np.radians(bend)]
    t = np.stack([[np.cos(x), np.sin(x)] for x in arms])
    perm = np.random.default_rng(perm_seed).permutation(4)
    pairs = mutual_best_pairs(cross_angle_matrix(t[perm]), 10.0)
    mapped = sorted(tuple(sorted((int(perm[i]), int(perm[j])))) for i, j in pairs)
    assert mapped == [(0, 1), (2, 3)]


def test_thesis_example_matrix() -> None:
    # the cross-angle matrix printed in thesis §3.5 pairs 1-3 and 2-4 at θ_thre = 10°
    m = np.array([[0, 78.0985, 0.4681, 77.6487], [78.0985, 0, 78.5672, 0.4504],
                  [0.4681, 78.5672, 0, 78.1167], [77.6487, 0.4504, 78.1167, 0]])
    np.fill_diagonal(m, np.inf)
    assert mutual_best_pairs(m, 10.0, repeat=False) == [(0, 2), (1, 3)]
    assert mutual_best_pairs(m, 0.3) == []
