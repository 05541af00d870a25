"""Brush templates (thesis §6.2) and the objective's regions (§6.3)."""

from __future__ import annotations

import numpy as np
import pytest

from planners.brush_templates import TEMPLATE_KINDS, BrushLibrary, fill_stamps
from planners.stroke_regions import stroke_regions
from robodraw_core.errors import ConfigError, InputError


@pytest.mark.parametrize("kind", TEMPLATE_KINDS)
def test_templates_grow_with_pressure(kind: str) -> None:
    lib = BrushLibrary(kind)
    areas = [int((lib.raster(p) == 255).sum()) for p in range(1, 51, 7)]
    assert all(b > a for a, b in zip(areas, areas[1:])), areas
    assert lib.sizes_px()[0] == pytest.approx(2.0) and lib.sizes_px()[-1] == pytest.approx(100.0)
    assert len(lib.sizes_px()) == 50
    # the largest template is 100 x 100 (disc) or 100 x 50 (drop), as Fig 6.13 / 6.15
    core = lib.raster(50) == 255
    ys, xs = np.nonzero(core)
    assert xs.max() - xs.min() + 1 == pytest.approx(100, abs=2)
    assert ys.max() - ys.min() + 1 == pytest.approx(100 * lib.aspect, abs=2)


def test_pressure_for_width_inverts_width() -> None:
    lib = BrushLibrary("water_drop")
    p = np.arange(1, 51)
    assert np.allclose(lib.pressure_for_width(lib.width_px(p)), p)
    assert lib.index(0).item() == 0 and lib.index(999).item() == 49  # clipped to the library


def test_water_drop_points_along_the_tangent() -> None:
    lib = BrushLibrary("water_drop")
    for angle, tail_dir in ((0.0, (-1, 0)), (np.pi / 2, (0, -1))):
        poly = lib.polygons(np.zeros(2), np.array(angle), np.array(50.0))
        far = poly[np.argmax(np.linalg.norm(poly, axis=1))]  # the pointed tail is farthest
        assert np.dot(far / np.linalg.norm(far), tail_dir) > 0.99


def test_stamps_fill_as_a_union() -> None:
    lib = BrushLibrary("circular_spray")
    c = np.array([[20.0, 20.0], [26.0, 20.0]])
    polys = lib.polygons(c, np.zeros(2), np.array([20.0, 20.0]))
    one = fill_stamps(np.zeros((40, 50), np.uint8), polys[:1]).sum()
    both = fill_stamps(np.zeros((40, 50), np.uint8), polys).sum()
    assert one < both < 2 * one  # overlapping stamps: union, not XOR


def test_bad_library_settings() -> None:
    with pytest.raises(ConfigError, match="template"):
        BrushLibrary("sponge")
    with pytest.raises(ConfigError, match="pressure range"):
        BrushLibrary(pres_min=5, pres_max=5)


def _bar(h: int = 60, w: int = 120) -> np.ndarray:
    m = np.zeros((h, w), bool)
    m[20:40, 15:105] = True
    return m


def test_regions_have_the_thesis_proportions() -> None:
    m = _bar()
    r = stroke_regions(m, (0.35, 0.65, 0.85))
    area = m.sum()
    assert r.inner.sum() <= 0.35 * area and r.inner.sum() >= 0.2 * area
    assert not (r.inner & ~m).any() and (r.inner | r.outer).sum() == area
    assert r.skin.sum() == pytest.approx(0.85 * area, rel=0.1)
    assert not (r.skin & m).any()
    total = r.inner.astype(int) + r.outer + r.skin + r.out_skin
    assert (total == 1).all()


def test_cost_map_is_the_weighted_objective() -> None:
    m = _bar()
    r = stroke_regions(m)
    painted = np.random.default_rng(3).random(m.shape) < 0.5
    w = (3.0, 1.0, 1.0, 3.0)
    cost, const = r.cost_map(w)
    p = r.terms(painted)
    assert const + float((painted * cost).sum()) == pytest.approx(sum(a * b for a, b in zip(w, p)))


def test_regions_reject_an_empty_mask() -> None:
    with pytest.raises(InputError, match="ink"):
        stroke_regions(np.zeros((10, 10), bool))
