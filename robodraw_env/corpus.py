"""Drawings to train and evaluate on: bundled images, a directory, or a seeded generator.

The generator makes thesis-like line drawings (uniform thin lines, 0.3 mm/px) built from the
junction types the corrector must handle — crosses, T, Y, L corners, curves and closed loops —
so that a seeded set of any size can be produced in code instead of being stored.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from planners.ground_truth import densify
from planners.types import Drawing
from robodraw_core.errors import InputError

DEFAULT_PX_PER_MM = 1.0 / 0.3
# the bundled drawings are the thesis's three case studies at its own scales (§5.3; how the
# sizes follow from its reference vertices: benchmarks/make_bundled_drawing.py)
BUNDLED_MM_PER_PX: dict[str, float] = {"pavilion": 0.3, "qinqing": 81.5 / 679, "tiger": 164.0 / 967}
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def bundled_drawing_paths() -> list[Path]:
    """Every drawing shipped in ``robodraw_env/data/drawings``, sorted by name."""
    base = Path(str(resources.files("robodraw_env") / "data" / "drawings"))
    return sorted(base.glob("*.png"))


def bundled_drawing_path(name: str = "pavilion") -> Path:
    """Path of a drawing shipped in ``robodraw_env/data/drawings``."""
    base = resources.files("robodraw_env") / "data" / "drawings"
    p = Path(str(base / f"{name}.png"))
    if not p.is_file():
        known = sorted(x.stem for x in Path(str(base)).glob("*.png"))
        raise InputError(f"no bundled drawing {name!r}; bundled: {known}")
    return p


def bundled_px_per_mm(path: str | Path) -> float | None:
    """The scale of a bundled drawing (``None`` for any other file)."""
    p = Path(path)
    try:
        bundled = p.resolve().parent == bundled_drawing_path().resolve().parent
    except OSError:
        return None
    mm = BUNDLED_MM_PER_PX.get(p.stem) if bundled else None
    return None if mm is None else 1.0 / mm


def load_image_drawing(path: str | Path, px_per_mm: float | None = None) -> Drawing:
    """Load an image as a Drawing through the planners' validating loader, at ``px_per_mm``
    (default: a bundled drawing's own scale, else 0.3 mm/px)."""
    from planners.drawing_io import load_drawing

    if px_per_mm is None:
        px_per_mm = bundled_px_per_mm(path) or DEFAULT_PX_PER_MM
    return load_drawing(path, px_per_mm=px_per_mm)


@dataclass(frozen=True)
class SyntheticSpec:
    """Parameters of generated line drawings."""

    size: int = 580
    line_width_px: int = 5
    min_strokes: int = 6
    max_strokes: int = 14
    px_per_mm: float = DEFAULT_PX_PER_MM
    line_width_px_max: int = 0  # > line_width_px: each drawing's width drawn in between
    hard_cases: bool = True  # loops with junctions, close parallels, hooks, close junctions


def _bezier(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, n: int = 40) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2


def _point_on(poly: np.ndarray, rng: np.random.Generator, lo: float = 0.25, hi: float = 0.75) -> tuple[np.ndarray, np.ndarray]:
    """A point inside a polyline (not near its ends) and the unit tangent there."""
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = rng.uniform(lo, hi) * cum[-1]
    i = int(np.clip(np.searchsorted(cum, s) - 1, 0, len(seg) - 1))
    f = (s - cum[i]) / max(seg[i], 1e-9)
    p = poly[i] + f * (poly[i + 1] - poly[i])
    t = (poly[i + 1] - poly[i]) / max(seg[i], 1e-9)
    return p, t


class _Sheet:
    """Accepts a new stroke only if it meets the others in clean, well-separated junctions."""

    def __init__(self, size: int, min_sep: float) -> None:
        self.size = size
        self.min_sep = min_sep
        self.ink = np.zeros((size, size), np.uint8)
        self.junctions: list[np.ndarray] = []
        self._dist: np.ndarray | None = None  # distance to the ink, until the next stroke

    def _distance(self) -> np.ndarray:
        """Distance of every pixel to the accepted ink: computed once per accepted stroke,
        not once per candidate (most candidates are refused)."""
        if self._dist is None:
            self._dist = cv2.distanceTransform((self.ink == 0).astype(np.uint8), cv2.DIST_L2, 3)
        return self._dist

    def try_add(self, poly: np.ndarray, max_junctions: int = 1 << 30, near_ok: bool = False,
                min_sep: float | None = None) -> bool:
        """Add ``poly`` if it meets the others in separate junctions; ``near_ok`` accepts
        a stroke that runs close alongside another without touching (parallel strokes)."""
        min_sep = self.min_sep if min_sep is None else min_sep
        pts = densify(poly)
        if len(pts) < 10:
            return False
        if self.junctions or self.ink.any():
            dt = self._distance()
            ij = np.clip(np.round(pts).astype(int), 0, self.size - 1)
            d = dt[ij[:, 1], ij[:, 0]]
        else:
            d = np.full(len(pts), np.inf)
        close = d < 12.0
        new_j: list[np.ndarray] = []
        i = 0
        while i < len(pts):
            if not close[i]:
                i += 1
                continue
            k = i
            while k < len(pts) and close[k]:
                k += 1
            run_min = i + int(np.argmin(d[i:k]))
            if d[run_min] > 1.5:  # passes near another stroke without meeting it
                if near_ok and d[run_min] > 3.0:
                    i = k
                    continue
                return False
            if k - i > 26:  # runs alongside another stroke: no clean junction
                return False
            new_j.append(pts[run_min])
            i = k
        if len(new_j) > max_junctions:
            return False
        for a_idx, a in enumerate(new_j):
            for b in self.junctions + new_j[:a_idx]:
                if np.linalg.norm(a - b) < min_sep:
                    return False
        p = np.round(pts * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(self.ink, [p], False, 1, 1, cv2.LINE_8, shift=4)
        self._dist = None
        self.junctions.extend(new_j)
        return True


@dataclass
class _Draft:
    """One drawing's generation state: the sheet's accepted strokes and the seeded ``rng``."""

    spec: SyntheticSpec
    rng: np.random.Generator
    sheet: _Sheet
    lines: list[np.ndarray]

    @property
    def s(self) -> float:
        return float(self.spec.size)

    @property
    def m(self) -> float:
        return 0.08 * self.s

    @property
    def line_w(self) -> float:
        return float(self.spec.line_width_px)

    def rand_pt(self) -> np.ndarray:
        return self.rng.uniform(self.m, self.s - self.m, size=2)

    def add(self, poly: np.ndarray, max_junctions: int = 1 << 30, **kw: object) -> bool:
        """Clip ``poly`` into the sheet and keep it if its junctions are clean."""
        poly = np.clip(poly, self.m * 0.5, self.s - self.m * 0.5)
        if self.sheet.try_add(poly, max_junctions, **kw):  # type: ignore[arg-type]
            self.lines.append(poly)
            return True
        return False


@dataclass(frozen=True)
class _Site:
    """Where a new stroke meets a base stroke: point ``p``, tangent ``t``, its ``normal``, the
    new stroke's direction ``d`` (50–130° off the tangent) and ``length``."""

    base: np.ndarray
    p: np.ndarray
    t: np.ndarray
    normal: np.ndarray
    d: np.ndarray
    length: float


def _rotate(d: np.ndarray, rad: float) -> np.ndarray:
    c, sn = np.cos(rad), np.sin(rad)
    return np.array([c * d[0] - sn * d[1], sn * d[0] + c * d[1]])


def _kind_cross(g: _Draft, st: _Site) -> None:
    g.add(np.array([st.p - st.d * st.length / 2, st.p + st.d * st.length / 2]))


def _kind_t(g: _Draft, st: _Site) -> None:
    sign = 1.0 if g.rng.random() < 0.5 else -1.0
    g.add(np.array([st.p, st.p + sign * st.d * st.length]))


def _kind_y(g: _Draft, st: _Site) -> None:
    """A stem ending on the base, two branches leaving its free end."""
    stem_end = st.p + st.d * st.length * 0.5
    if g.add(np.array([st.p, stem_end])):
        for side in (-1.0, 1.0):
            dd = _rotate(st.d, np.deg2rad(side * g.rng.uniform(25, 45)))
            g.add(np.array([stem_end, stem_end + dd * st.length * 0.5]))


def _kind_l(g: _Draft, st: _Site) -> None:
    a = g.rand_pt()
    corner = a + g.rng.uniform(0.15, 0.3) * g.s * np.array([1.0, 0.0])
    end = corner + g.rng.uniform(0.15, 0.3) * g.s * np.array([0.0, 1.0])
    g.add(np.array([a, corner, end]))


def _kind_loop(g: _Draft, st: _Site) -> None:
    """A free-standing closed stroke, like a window: the brush cuts its corners, and a line
    crossing a small loop cannot be reconnected by elongating any end."""
    c = g.rand_pt()
    r = g.rng.uniform(0.05, 0.09) * g.s
    th = np.linspace(0, 2 * np.pi, 60)
    g.add(np.stack([c[0] + r * np.cos(th), c[1] + 0.7 * r * np.sin(th)], 1), max_junctions=0)


def _kind_loopx(g: _Draft, st: _Site) -> None:
    """A loop that a base stroke runs into or across: junctions on a closed stroke."""
    r = g.rng.uniform(0.05, 0.09) * g.s
    c = st.p + st.normal * r * g.rng.uniform(0.2, 0.8) * (1 if g.rng.random() < 0.5 else -1)
    th = np.linspace(0, 2 * np.pi, 60)
    g.add(np.stack([c[0] + r * np.cos(th), c[1] + r * np.sin(th)], 1), max_junctions=2)


def _kind_parallel(g: _Draft, st: _Site) -> None:
    """A stroke close alongside the base (2.5-4 line widths apart), not touching it."""
    off = st.normal * g.line_w * g.rng.uniform(2.5, 4.0) * (1 if g.rng.random() < 0.5 else -1)
    seg = st.base + off
    k0, k1 = sorted(g.rng.integers(0, len(seg), 2))
    if k1 - k0 >= 3:
        g.add(seg[k0:k1 + 1], near_ok=True)


def _kind_hook(g: _Draft, st: _Site) -> None:
    """A T stem whose free end turns back sharply (a corner inside one stroke)."""
    sign = 1.0 if g.rng.random() < 0.5 else -1.0
    tip = st.p + sign * st.d * st.length
    back = np.deg2rad(g.rng.uniform(120, 160)) * (1 if g.rng.random() < 0.5 else -1)
    dd = sign * _rotate(st.d, back)
    g.add(np.array([st.p, tip, tip + dd * st.length * 0.25]))


def _kind_close_t(g: _Draft, st: _Site) -> None:
    """Two stems meeting the base closer than a few line widths apart."""
    sign = 1.0 if g.rng.random() < 0.5 else -1.0
    gap = g.line_w * g.rng.uniform(2.0, 3.5)
    if g.add(np.array([st.p, st.p + sign * st.d * st.length]), min_sep=gap * 0.8):
        q = st.p + st.t * gap
        g.add(np.array([q, q + sign * st.d * st.length * 0.8]), min_sep=gap * 0.8)


def _kind_curve(g: _Draft, st: _Site) -> None:
    a, b = st.p, st.p + st.d * st.length
    g.add(_bezier(a, (a + b) / 2 + st.normal * g.rng.normal(0, 0.08 * g.s), b))


# what a stroke added to the base strokes may be, and how often (hard cases: the junctions
# a corrector finds hardest — loops with junctions, close parallels, hooks, close junctions)
_KINDS = {"cross": _kind_cross, "T": _kind_t, "Y": _kind_y, "L": _kind_l, "loop": _kind_loop,
          "curve": _kind_curve, "loopx": _kind_loopx, "parallel": _kind_parallel,
          "hook": _kind_hook, "closeT": _kind_close_t}
_HARD_KINDS = (["cross", "T", "Y", "L", "loop", "curve", "loopx", "parallel", "hook", "closeT"],
               [0.18, 0.22, 0.1, 0.08, 0.06, 0.1, 0.08, 0.07, 0.06, 0.05])
_EASY_KINDS = (["cross", "T", "Y", "L", "loop", "curve"], [0.25, 0.3, 0.15, 0.1, 0.08, 0.12])


def _add_base_strokes(g: _Draft, n: int) -> None:
    """Long, gently bent strokes across the sheet that the others then meet."""
    attempts = 0
    while len(g.lines) < max(2, n // 3) and attempts < 200:
        attempts += 1
        a, b = g.rand_pt(), g.rand_pt()
        if np.linalg.norm(b - a) < 0.4 * g.s:
            continue
        bend = g.rng.normal(0.0, 0.12 * g.s, size=2)
        g.add(_bezier(a, (a + b) / 2 + bend, b))


def _pick_site(g: _Draft) -> _Site:
    """A point on a random accepted stroke and a direction leaving it at 50–130°."""
    rng = g.rng
    base = g.lines[int(rng.integers(len(g.lines)))]
    p, t = _point_on(base, rng)
    normal = np.array([-t[1], t[0]])
    length = rng.uniform(0.15, 0.35) * g.s
    ang = np.deg2rad(rng.uniform(50, 130))
    d = np.cos(ang) * t + np.sin(ang) * normal
    return _Site(base, p, t, normal, d, length)


def generate_polylines(spec: SyntheticSpec, rng: np.random.Generator) -> list[np.ndarray]:
    """Random strokes that meet in crosses, T and Y junctions, with L corners and loops.

    Junctions are kept at least ~6 line widths apart so that each is a clean, separate
    junction (as in the thesis's drawings) rather than a blob where many strokes pile up.
    """
    n = int(rng.integers(spec.min_strokes, spec.max_strokes + 1))
    g = _Draft(spec, rng, _Sheet(spec.size, min_sep=max(18.0, 6.0 * spec.line_width_px)), [])
    _add_base_strokes(g, n)
    names, probs = _HARD_KINDS if spec.hard_cases else _EASY_KINDS
    attempts = 0
    while len(g.lines) < n and attempts < 400:
        attempts += 1
        kind = rng.choice(names, p=probs)
        _KINDS[str(kind)](g, _pick_site(g))
    return g.lines


def render_polylines(polylines: Sequence[np.ndarray], size: int, width: int) -> np.ndarray:
    """Black-on-white uint8 image of the polylines (anti-aliased)."""
    img = np.full((size, size), 255, np.uint8)
    for poly in polylines:
        pts = np.round(np.asarray(poly) * 16).astype(np.int32).reshape(-1, 1, 2)
        closed = bool(np.allclose(poly[0], poly[-1]))
        cv2.polylines(img, [pts], closed, 0, width, cv2.LINE_AA, shift=4)
    return img


def synthetic_drawing(rng: np.random.Generator, spec: SyntheticSpec | None = None,
                      source: str = "synthetic") -> Drawing:
    """One generated line drawing (its line width drawn from the spec's range)."""
    spec = spec or SyntheticSpec()
    if spec.line_width_px_max > spec.line_width_px:
        from dataclasses import replace

        spec = replace(spec, line_width_px=int(rng.integers(spec.line_width_px,
                                                            spec.line_width_px_max + 1)))
    gray = render_polylines(generate_polylines(spec, rng), spec.size, spec.line_width_px)
    return Drawing(ink=gray < 128, px_per_mm=spec.px_per_mm, source=source, gray=gray)


def drawing_by_id(drawing_id: int, spec: SyntheticSpec | None = None) -> Drawing:
    """The generated drawing with this id (its split is ``splits.bucket(id)``)."""
    return synthetic_drawing(np.random.default_rng(int(drawing_id)), spec,
                             source=f"synthetic:{int(drawing_id)}")


class Corpus(abc.ABC):
    """A source of drawings sampled with the env's ``np_random``."""

    @abc.abstractmethod
    def sample(self, rng: np.random.Generator) -> Drawing:
        """One drawing; all randomness from ``rng``."""


class SyntheticCorpus(Corpus):
    """Generated drawings; each has an id whose last digit puts it in one split."""

    def __init__(self, spec: SyntheticSpec | None = None, split: str = "all") -> None:
        self.spec = spec or SyntheticSpec()
        self.split = split

    def sample(self, rng: np.random.Generator) -> Drawing:
        from robodraw_env.splits import split_id

        return drawing_by_id(split_id(rng, self.split), self.spec)


class FileCorpus(Corpus):
    """Images from a list of files or a directory (sorted, so sampling is reproducible)."""

    def __init__(self, paths: Sequence[str | Path] | str | Path, px_per_mm: float | None = None,
                 size: int | None = None, split: str = "all") -> None:
        if isinstance(paths, (str, Path)):
            p = Path(paths)
            if p.is_dir():
                files = sorted(x for x in p.iterdir() if x.suffix.lower() in IMAGE_SUFFIXES)
                if not files:
                    raise InputError(f"{p}: no images ({', '.join(IMAGE_SUFFIXES)}) in this directory")
            elif p.is_file():
                files = [p]
            else:
                raise InputError(f"{p}: no such file or directory")
        else:
            files = [Path(x) for x in paths]
        if split != "all":
            from robodraw_env.splits import filter_split

            try:
                files = filter_split(files, split)
            except ValueError as exc:
                raise InputError(f"{paths}: {exc}") from None
        self.files = files
        self.px_per_mm = px_per_mm
        self.size = size
        self._cache: dict[Path, Drawing] = {}

    def sample(self, rng: np.random.Generator) -> Drawing:
        f = self.files[int(rng.integers(len(self.files)))]
        if f not in self._cache:
            d = load_image_drawing(f, self.px_per_mm)
            if self.size is not None and d.shape != (self.size, self.size):
                d = resize_drawing(d, self.size)
            self._cache[f] = d
        return self._cache[f]


class KanjiCorpus(Corpus):
    """KanjiVG characters (the ``kanjivg`` package) rendered as uniform-width line drawings.

    Calligraphy-like targets with many T and L joints; ``chars`` defaults to the planners'
    80-character evaluation set.
    """

    def __init__(self, chars: str | None = None, size: int = 580, line_width_px: int = 5,
                 split: str = "all") -> None:
        from planners.extract_corpus import CORPUS
        from robodraw_env.splits import filter_split

        self.chars = filter_split(list(dict.fromkeys(chars or CORPUS)), split)
        self.size = size
        self.width = float(line_width_px)
        self._cache: dict[str, Drawing] = {}

    def sample(self, rng: np.random.Generator) -> Drawing:
        from planners.ground_truth import kanji_drawing

        c = self.chars[int(rng.integers(len(self.chars)))]
        if c not in self._cache:
            sd = kanji_drawing(c, self.size, self.width)
            self._cache[c] = Drawing(ink=sd.gray < 128, px_per_mm=DEFAULT_PX_PER_MM,
                                     source=f"kanjivg:{c}", gray=sd.gray)
        return self._cache[c]


def resize_drawing(d: Drawing, size: int) -> Drawing:
    """Scale a drawing so its longer side is ``size`` px, keeping its physical size."""
    h, w = d.shape
    k = size / max(h, w)
    gray = d.gray if d.gray is not None else np.where(d.ink, 0, 255).astype(np.uint8)
    new = cv2.resize(gray, (max(1, round(w * k)), max(1, round(h * k))), interpolation=cv2.INTER_AREA)
    return Drawing(ink=new < 128, px_per_mm=d.px_per_mm * k, source=d.source, gray=new)


def make_corpus(name: str, size: int = 580, line_width_px: int = 5, line_width_px_max: int = 0,
                split: str = "all") -> Corpus:
    """``"synthetic"``, ``"kanji"``, ``"bundled"``, or a path to an image or a directory;
    ``split`` keeps only the drawings of that split (``robodraw_env.splits``)."""
    if name == "synthetic":
        # same physical scale (0.3 mm/px) at every size: a smaller canvas is a smaller drawing
        k = size / 580
        return SyntheticCorpus(SyntheticSpec(size=size, line_width_px=line_width_px,
                                             line_width_px_max=line_width_px_max,
                                             min_strokes=max(3, round(6 * k)),
                                             max_strokes=max(5, round(14 * k))), split)
    if name == "kanji":
        return KanjiCorpus(size=size, line_width_px=line_width_px, split=split)
    if name == "bundled":
        return FileCorpus(bundled_drawing_paths(), split=split)
    return FileCorpus(name, size=size if size != 580 else None, split=split)
