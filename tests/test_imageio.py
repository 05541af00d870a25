"""Loading images: every bad input is a one-line InputError naming the file."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from planners.drawing_io import load_drawing
from robodraw_core.errors import InputError
from robodraw_core.imageio import MAX_SIDE_PX, PolarityWarning, binarize, otsu_threshold


def _line_image(h: int = 64, w: int = 64) -> np.ndarray:
    g = np.full((h, w), 255, np.uint8)
    g[30:34, 8:56] = 0
    return g


def _save(tmp_path: Path, arr: np.ndarray, name: str = "a.png", mode: str | None = None) -> Path:
    p = tmp_path / name
    Image.fromarray(arr, mode=mode).save(p) if mode else Image.fromarray(arr).save(p)
    return p


def test_loads_gray_line_drawing_as_ink_mask(tmp_path: Path) -> None:
    d = load_drawing(_save(tmp_path, _line_image()))
    assert d.ink.dtype == bool and d.shape == (64, 64)
    assert d.ink[31, 20] and not d.ink[5, 5]
    assert int(d.ink.sum()) == 4 * 48
    assert d.px_per_mm == pytest.approx(1 / 0.3)
    assert d.size_mm == pytest.approx((64 * 0.3, 64 * 0.3))


def test_colour_image_uses_luminance(tmp_path: Path) -> None:
    rgb = np.full((64, 64, 3), 255, np.uint8)
    rgb[30:34, 8:56] = (200, 0, 0)  # dark red ink: luminance ~60
    d = load_drawing(_save(tmp_path, rgb))
    assert d.ink[31, 20] and int(d.ink.sum()) == 4 * 48


def test_alpha_is_composited_on_white_paper(tmp_path: Path) -> None:
    rgba = np.zeros((64, 64, 4), np.uint8)  # fully transparent black = paper
    rgba[30:34, 8:56] = (0, 0, 0, 255)
    d = load_drawing(_save(tmp_path, rgba))
    assert int(d.ink.sum()) == 4 * 48 and not d.ink[0, 0]


def test_sixteen_bit_gray(tmp_path: Path) -> None:
    g = (_line_image().astype(np.uint16) * 257)
    p = tmp_path / "g16.png"
    Image.fromarray(g).save(p)
    d = load_drawing(p)
    assert int(d.ink.sum()) == 4 * 48


def test_inverted_polarity_is_detected_and_flagged(tmp_path: Path) -> None:
    p = _save(tmp_path, 255 - _line_image())
    with pytest.warns(PolarityWarning, match="inverted"):
        d = load_drawing(p)
    assert d.ink[31, 20] and int(d.ink.sum()) == 4 * 48
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InputError, match="not a line drawing"):
            load_drawing(p, polarity="dark_on_light")


@pytest.mark.parametrize("value, what", [(255, "blank"), (0, "all ink")])
def test_uniform_images_are_refused(tmp_path: Path, value: int, what: str) -> None:
    p = _save(tmp_path, np.full((32, 32), value, np.uint8))
    with pytest.raises(InputError, match=what) as exc:
        load_drawing(p)
    assert str(p) in str(exc.value)


def test_nonexistent_and_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        load_drawing(tmp_path / "missing.png")
    with pytest.raises(InputError, match="is a directory"):
        load_drawing(tmp_path)


def test_not_an_image(tmp_path: Path) -> None:
    p = tmp_path / "notes.png"
    p.write_text("this is not a picture\n")
    with pytest.raises(InputError, match="not an image") as exc:
        load_drawing(p)
    assert str(p) in str(exc.value)


def test_truncated_file(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    src = _save(tmp_path, rng.integers(0, 256, (128, 128), dtype=np.uint8), "full.png")
    data = src.read_bytes()
    p = tmp_path / "cut.png"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="truncated") as exc:
        load_drawing(p)
    assert "\n" not in str(exc.value)


def test_tiny_and_gigantic_images_name_the_limit(tmp_path: Path) -> None:
    p = _save(tmp_path, np.zeros((1, 1), np.uint8), "one.png")
    with pytest.raises(InputError, match="at least 8 px"):
        load_drawing(p)
    big = tmp_path / "wide.png"
    Image.new("L", (MAX_SIDE_PX + 1, 8), 255).save(big)
    with pytest.raises(InputError, match=f"limit is {MAX_SIDE_PX} px"):
        load_drawing(big)


def test_bad_threshold_and_scale(tmp_path: Path) -> None:
    p = _save(tmp_path, _line_image())
    with pytest.raises(InputError, match="threshold"):
        load_drawing(p, threshold="median")
    with pytest.raises(InputError, match="px_per_mm"):
        load_drawing(p, px_per_mm=0.0)
    d = load_drawing(p, threshold=100)
    assert int(d.ink.sum()) == 4 * 48


def test_otsu_splits_two_levels() -> None:
    g = np.concatenate([np.full(100, 40), np.full(300, 210)]).astype(np.uint8)
    t = otsu_threshold(g)
    assert 40 <= t < 210
    ink, inv = binarize(g.reshape(20, 20))
    assert not inv and int(ink.sum()) == 100
