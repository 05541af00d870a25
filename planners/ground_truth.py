"""Synthetic line drawings with known strokes and junctions, and the metrics that score them.

Used by the tests (cross, T, Y, L, loop, parallel lines, dots, noise) and by the evaluation
corpus (KanjiVG centrelines rendered as uniform-width lines, see :func:`kanji_drawing`).
Coordinates are pixels, x right, y down.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial import cKDTree

from planners.types import Drawing
from robodraw_core.errors import InputError

_SHIFT = 4  # cv2 sub-pixel bits


@dataclass
class SyntheticDrawing:
    """A rendered drawing and its ground truth: centreline polylines and junction points."""

    gray: np.ndarray
    strokes: list[np.ndarray]
    junctions: np.ndarray  # (J, 2) xy
    width: float
    name: str = ""
    expect: dict[str, int] = field(default_factory=dict)
    stroke_widths: np.ndarray | None = None
    """Per-stroke line widths where they differ (brush glyphs); ``width`` is their median."""

    def drawing(self, px_per_mm: float = 1 / 0.3) -> Drawing:
        return Drawing(ink=self.gray < 128, px_per_mm=px_per_mm, source=self.name, gray=self.gray)


def densify(poly: np.ndarray, step: float = 1.0) -> np.ndarray:
    """Resample a polyline every ``step`` px (keeping its end points)."""
    p = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return p.copy()
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] <= 0:
        return p[:1].copy()
    t = np.linspace(0.0, s[-1], max(2, int(np.ceil(s[-1] / step)) + 1))
    return np.stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])], axis=1)


def render(strokes: list[np.ndarray], shape: tuple[int, int], width: float,
           dots: list[np.ndarray] | None = None) -> np.ndarray:
    """Uniform-width round-capped lines, black on white (anti-aliased), uint8 (H, W)."""
    img = np.full(shape, 255, dtype=np.uint8)
    th = max(1, int(round(width)))
    for s in strokes:
        pts = np.round(np.asarray(s, dtype=np.float64) * (1 << _SHIFT)).astype(np.int32)
        cv2.polylines(img, [pts.reshape(-1, 1, 2)], False, 0, th, cv2.LINE_AA, _SHIFT)
    for d in dots or []:
        c = tuple(int(round(v * (1 << _SHIFT))) for v in d)
        cv2.circle(img, c, int(round(width / 2 * (1 << _SHIFT))), 0, -1, cv2.LINE_AA, _SHIFT)
    return img


def _arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int = 64) -> np.ndarray:
    t = np.linspace(a0, a1, n)
    return np.stack([cx + r * np.cos(t), cy + r * np.sin(t)], axis=1)


def shape(name: str, size: int = 160, width: float = 8.0) -> SyntheticDrawing:
    """A named test shape with its true strokes, junctions and expected counts."""
    c = size / 2
    a = size * 0.15
    b = size * 0.85
    seg = lambda *p: np.array(p, dtype=np.float64)  # noqa: E731
    dots: list[np.ndarray] = []
    if name == "cross":
        strokes = [seg((a, c), (b, c)), seg((c, a), (c, b))]
        junctions = [(c, c)]
        expect = {"strokes": 2, "junctions": 1}
    elif name == "tee":
        strokes = [seg((a, a), (b, a)), seg((c, a), (c, b))]
        junctions = [(c, a)]
        expect = {"strokes": 2, "junctions": 1}
    elif name == "wye":  # trunk continuing smoothly into one branch, the other branching off
        strokes = [seg((c, b), (c, c), (c + 0.12 * size, a)), seg((c, c), (a, a + 0.05 * size))]
        junctions = [(c, c)]
        expect = {"strokes": 2, "junctions": 1}
    elif name == "ell":  # a turn inside one stroke, 横折: right, then down
        strokes = [seg((a, a), (b, a), (b, b))]
        junctions = []
        expect = {"strokes": 1, "junctions": 0}
    elif name == "loop":
        strokes = [_arc(c, c, size * 0.32, 0, 2 * np.pi, 96)]
        junctions = []
        expect = {"strokes": 1, "junctions": 0, "closed": 1}
    elif name == "parallel":
        strokes = [seg((a, c - 3 * width), (b, c - 3 * width)), seg((a, c), (b, c)),
                   seg((a, c + 3 * width), (b, c + 3 * width))]
        junctions = []
        expect = {"strokes": 3, "junctions": 0}
    elif name == "dots":
        dots = [np.array([a + 10, a + 10]), np.array([c, c]), np.array([b - 10, b - 10])]
        strokes = []
        junctions = []
        expect = {"strokes": 3, "junctions": 0}
    elif name == "star":  # a junction of three lines through one point: six arms
        strokes = [seg((a, c), (b, c)), seg((c - 0.25 * size, a), (c + 0.25 * size, b)),
                   seg((c + 0.25 * size, a), (c - 0.25 * size, b))]
        junctions = [(c, c)]
        expect = {"strokes": 3, "junctions": 1}
    else:
        raise ValueError(f"unknown synthetic shape {name!r}")
    gray = render(strokes, (size, size), width, dots)
    truth = [densify(s) for s in strokes] + [d.reshape(1, 2) for d in dots]
    return SyntheticDrawing(gray, truth, np.array(junctions, dtype=np.float64).reshape(-1, 2),
                            width, name, expect)


SHAPES = ("cross", "tee", "wye", "ell", "loop", "parallel", "dots", "star")


def add_noise(gray: np.ndarray, rng: np.random.Generator, specks: int = 40,
              holes: int = 15, speck_px: int = 2) -> np.ndarray:
    """Salt specks on the paper and pin-holes in the ink (each speck_px × speck_px)."""
    out = gray.copy()
    h, w = out.shape
    for value, count, want_ink in ((0, specks, False), (255, holes, True)):
        placed = 0
        for _ in range(count * 50):
            if placed >= count:
                break
            y, x = int(rng.integers(0, h - speck_px)), int(rng.integers(0, w - speck_px))
            patch = gray[max(0, y - 3):y + speck_px + 3, max(0, x - 3):x + speck_px + 3]
            if want_ink and not (patch < 128).all():
                continue
            if not want_ink and (patch < 250).any():
                continue
            out[y:y + speck_px, x:x + speck_px] = value
            placed += 1
    return out


# ---------------------------------------------------------------------------------------
# KanjiVG centrelines → line drawings with ground truth
# ---------------------------------------------------------------------------------------

_TOKEN = re.compile(r"[MmCcSsLlHhVvZz]|-?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def parse_svg_path(d: str, samples_per_curve: int = 24) -> np.ndarray:
    """Points along an SVG path (M, L, H, V, C, S, Z; absolute and relative)."""
    toks = _TOKEN.findall(d)
    pts: list[np.ndarray] = []
    cur = np.zeros(2)
    start = np.zeros(2)
    last_ctrl: np.ndarray | None = None
    cmd = ""
    i = 0
    t = np.linspace(0.0, 1.0, samples_per_curve + 1)[1:, None]

    def num() -> float:
        nonlocal i
        v = float(toks[i])
        i += 1
        return v

    while i < len(toks):
        if toks[i].isalpha():
            cmd = toks[i]
            i += 1
            if cmd in "Zz":
                pts.append(start.copy())
                cur = start.copy()
                continue
        rel = cmd.islower()
        c = cmd.upper()
        base = cur if rel else np.zeros(2)
        if c == "M":
            cur = base + np.array([num(), num()])
            start = cur.copy()
            pts.append(cur.copy())
            cmd = "l" if rel else "L"
            last_ctrl = None
        elif c == "L":
            cur = base + np.array([num(), num()])
            pts.append(cur.copy())
            last_ctrl = None
        elif c == "H":
            cur = np.array([num() + (cur[0] if rel else 0.0), cur[1]])
            pts.append(cur.copy())
        elif c == "V":
            cur = np.array([cur[0], num() + (cur[1] if rel else 0.0)])
            pts.append(cur.copy())
        elif c in "CS":
            if c == "C":
                p1 = base + np.array([num(), num()])
            else:
                p1 = 2 * cur - last_ctrl if last_ctrl is not None else cur.copy()
            p2 = base + np.array([num(), num()])
            p3 = base + np.array([num(), num()])
            p0 = cur
            curve = ((1 - t) ** 3) * p0 + 3 * ((1 - t) ** 2) * t * p1 + 3 * (1 - t) * t ** 2 * p2 \
                + t ** 3 * p3
            pts.extend(curve)
            cur = p3
            last_ctrl = p2
        else:
            raise ValueError(f"unsupported SVG path command {cmd!r}")
    return np.array(pts, dtype=np.float64).reshape(-1, 2)


def kanjivg_dir() -> Path:
    """Where the ``kanjivg`` package keeps its SVGs (``pip install kanjivg``)."""
    from importlib import metadata

    try:
        files = metadata.files("kanjivg") or []
    except metadata.PackageNotFoundError:
        from robodraw_core.errors import MissingExtraError

        raise MissingExtraError("kanjivg", "kanji") from None
    for f in files:
        if str(f).endswith(".svg"):
            return Path(f.locate()).parent
    raise InputError("kanjivg is installed but ships no SVG files; reinstall it (pip install --force-reinstall kanjivg)")


def kanji_strokes(char: str, size: int = 580, margin: float = 0.06) -> list[np.ndarray]:
    """Centreline polylines of a KanjiVG character scaled to ``size`` px."""
    path = kanjivg_dir() / f"{ord(char):05x}.svg"
    text = path.read_text(encoding="utf-8")
    ds = re.findall(r'<path[^>]*?\sd="([^"]+)"', text)
    scale = size * (1 - 2 * margin) / 109.0
    off = size * margin
    return [densify(parse_svg_path(d) * scale + off) for d in ds]


def _nearest_on(poly: np.ndarray, p: np.ndarray) -> tuple[float, np.ndarray]:
    a, b = poly[:-1], poly[1:]
    ab = b - a
    ll = (ab ** 2).sum(axis=1)
    t = np.clip(((p - a) * ab).sum(axis=1) / np.where(ll > 0, ll, 1), 0, 1)
    q = a + ab * t[:, None]
    d = np.linalg.norm(q - p, axis=1)
    k = int(np.argmin(d))
    return float(d[k]), q[k]


def snap_touching_ends(strokes: list[np.ndarray], width: float, reach: float = 1.5) -> list[np.ndarray]:
    """Extend each stroke end within ``reach`` line widths of another stroke onto its centreline.

    KanjiVG strokes that touch in the printed character (drawn 3/109 of the box wide, about
    twice the width used here) often stop short of each other's centreline; snapped, a
    touching pair makes a clean T (or L) junction instead of a hair-line gap.
    """
    out = [s.copy() for s in strokes]
    for i, s in enumerate(out):
        for which in (0, -1):
            p = s[which]
            best = (np.inf, None)
            for j, o in enumerate(out):
                if j == i or len(o) < 2:
                    continue
                d, q = _nearest_on(o, p)
                if d < best[0]:
                    best = (d, q)
            if best[1] is not None and 0.5 < best[0] <= reach * width:
                ext = densify(np.array([p, best[1]]))
                out[i] = np.vstack([ext[::-1][:-1], s]) if which == 0 else np.vstack([s, ext[1:]])
                s = out[i]
    return out


OVERHANG_W = 0.5
"""The shortest overhang (line widths past the crossed stroke's centreline) that is a junction's
arm in the ground truth: it shows as far past that stroke's ink edge."""


def _overhang(st: np.ndarray, end: int, others: list[np.ndarray], width: float) -> bool:
    """Whether the end ``end`` (0 or -1) of ``st`` runs on across one of ``others`` and past
    its centreline by :data:`OVERHANG_W` line widths (and 2.5 px)."""
    e = st[end]
    seq = st if end == 0 else st[::-1]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seq, axis=0), axis=1))])
    inner = seq[min(len(seq) - 1, int(np.searchsorted(s, 3 * width)))]
    over = max(OVERHANG_W * width, 2.5)
    for o in others:
        if len(o) < 2:
            continue
        d, qo = _nearest_on(o, e)
        j = int(np.argmin(np.linalg.norm(o - qo, axis=1)))
        t = o[min(len(o) - 1, j + 3)] - o[max(0, j - 3)]
        nt = float(np.linalg.norm(t))
        if nt < 1e-9:
            continue
        nrm = np.array([-t[1], t[0]]) / nt
        side_e, side_in = float((e - qo) @ nrm), float((inner - qo) @ nrm)
        if side_e * side_in < 0 and abs(side_e) > over:
            return True  # the end lies across the other stroke, this far past its centreline
    return False


def true_junctions(strokes: list[np.ndarray], width: float) -> np.ndarray:
    """Junctions: places where the inks of strokes meet with at least three arms.

    A stroke passing through the meeting point adds two arms, one ending there adds one; an
    arm must reach more than two line widths beyond the point to count (shorter ones are a
    tick inside the junction blob), except the short side of a stroke that runs on through
    the point: an *overhang* reaching :data:`OVERHANG_W` line widths (and 2.5 px) past it
    shows past the other stroke's ink as a crossing does (a box's corner closed by a brush).
    Two stroke ends meeting (an L corner) are no junction.
    """
    pts: list[np.ndarray] = []
    trees = [cKDTree(s) for s in strokes]
    for i in range(len(strokes)):
        for j in range(i + 1, len(strokes)):
            d, _ = trees[j].query(strokes[i], distance_upper_bound=width)
            close = np.isfinite(d) & (d < width * 0.75)
            if not close.any():
                continue
            idx = np.nonzero(close)[0]
            runs = np.split(idx, np.nonzero(np.diff(idx) > 1)[0] + 1)
            for r in runs:
                k = r[int(np.argmin(d[r]))]
                pts.append(strokes[i][k])
    if not pts:
        return np.zeros((0, 2))
    p = np.array(pts)
    # merge points closer than 1.5 widths (three strokes at one place)
    tree = cKDTree(p)
    groups = tree.query_ball_point(p, r=1.5 * width)
    seen = np.zeros(len(p), bool)
    out = []
    for k in range(len(p)):
        if seen[k]:
            continue
        g = [x for x in groups[k] if not seen[x]]
        seen[g] = True
        q = p[g].mean(axis=0)
        arms = 0
        near = []
        for st in strokes:
            dd = np.linalg.norm(st - q, axis=1)
            k = int(np.argmin(dd))
            if dd[k] < 1.5 * width:
                near.append((st, k))
        for n_i, (st, k) in enumerate(near):
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(st, axis=0), axis=1))])
            a, b = s[k], s[-1] - s[k]
            arms += int(a > 2 * width) + int(b > 2 * width)
            if min(a, b) <= 2 * width < max(a, b):
                others = [o for m, (o, _) in enumerate(near) if m != n_i]
                arms += int(_overhang(st, 0 if a < b else -1, others, width))
        if arms >= 3:
            out.append(q)
    return np.array(out).reshape(-1, 2)


def kanji_drawing(char: str, size: int = 580, width: float = 8.0) -> SyntheticDrawing:
    """A KanjiVG character as a uniform-width line drawing with ground-truth strokes."""
    strokes = snap_touching_ends(kanji_strokes(char, size), width)
    gray = render(strokes, (size, size), width)
    return SyntheticDrawing(gray, [densify(s) for s in strokes], true_junctions(strokes, width),
                            width, name=char)


# ---------------------------------------------------------------------------------------
# metrics
# ---------------------------------------------------------------------------------------

def strokes_recovered(truth: list[np.ndarray], extracted: list[np.ndarray], width: float | np.ndarray,
                      tol: float | None = None, alone: bool = True) -> np.ndarray:
    """For each true stroke: is it recovered whole, by one extracted stroke and by itself?

    Covered means every point of the true centreline, less one line width at each end (the
    skeleton stops short of a round cap), lies within ``tol`` (default 0.5·width + 2 px) of
    that one extracted polyline. ``width`` may be one value per true stroke. With ``alone``
    (the default) that extracted stroke must also not run on into other strokes: at most
    3 line widths + 4 px of it lies outside ``tol`` of the true stroke (a tick, an end joined
    to a junction's centre), so a box traced as one long stroke recovers none of its sides.
    ``alone=False`` is the older, lenient count (one extracted stroke may cover several).
    """
    widths = np.broadcast_to(np.asarray(width, dtype=np.float64), (len(truth),))
    if not extracted:
        return np.zeros(len(truth), bool)
    dens = [densify(e, 0.5) for e in extracted]
    allp = np.vstack(dens)
    lab = np.concatenate([np.full(len(e), k) for k, e in enumerate(dens)])
    tree = cKDTree(allp)
    out = np.zeros(len(truth), bool)
    for i, t in enumerate(truth):
        width = float(widths[i])
        tol_i = 0.5 * width + 2.0 if tol is None else tol
        t = densify(t, 1.0)
        if len(t) > 1:
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(t, axis=0), axis=1))])
            keep = (s >= width) & (s <= s[-1] - width)
            core = t[keep] if keep.sum() >= 1 else t[[len(t) // 2]]
        else:
            core = t
        cand: set[int] | None = None
        for hits in tree.query_ball_point(core, r=tol_i):
            labs = set(lab[hits].tolist())
            cand = labs if cand is None else cand & labs
            if not cand:
                break
        if cand and alone:
            tt = cKDTree(t)
            cand = {k for k in cand
                    if 0.5 * float((tt.query(dens[k])[0] > tol_i).sum()) <= 3 * width + 4.0}
        out[i] = bool(cand)
    return out


def junction_recall(truth: np.ndarray, found: np.ndarray, width: float,
                    tol: float | None = None) -> tuple[float, float]:
    """(recall, precision) of junction points matched within ``tol`` (default 1.5·width)."""
    tol = 1.5 * width if tol is None else tol
    truth = np.asarray(truth).reshape(-1, 2)
    found = np.asarray(found).reshape(-1, 2)
    if len(truth) == 0:
        return 1.0, (1.0 if len(found) == 0 else 0.0)
    if len(found) == 0:
        return 0.0, 1.0
    d_t = cKDTree(found).query(truth)[0]
    d_f = cKDTree(truth).query(found)[0]
    return float((d_t <= tol).mean()), float((d_f <= tol).mean())


# ---------------------------------------------------------------------------------------
# varied renderings: what a drawing from elsewhere looks like
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RenderVariation:
    """Ranges of the rendering variations of :func:`varied_kanji_drawing` (each drawn per item)."""

    width_px: tuple[float, float] = (3.0, 12.0)
    end_shift_w: tuple[float, float] = (-0.35, 1.0)
    """A stroke end meeting another stroke lands this many line widths past its centreline
    (negative: stops short, still touching; positive: overshoots into a tick)."""
    wobble_px: tuple[float, float] = (0.0, 1.5)
    """Amplitude of a smooth sideways wobble of every centreline (wavelength 30–90 px)."""
    blur_sigma_px: tuple[float, float] = (0.0, 1.2)


def _wobble(poly: np.ndarray, amp: float, rng: np.random.Generator) -> np.ndarray:
    if amp <= 0 or len(poly) < 3:
        return poly
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    tan = np.gradient(poly, axis=0)
    tan /= np.maximum(np.linalg.norm(tan, axis=1, keepdims=True), 1e-9)
    nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    off = np.zeros(len(poly))
    for _ in range(2):
        lam = rng.uniform(30.0, 90.0)
        off += np.sin(2 * np.pi * s / lam + rng.uniform(0, 2 * np.pi))
    return poly + nrm * (amp * off / 2)[:, None]


def _shift_touching_ends(strokes: list[np.ndarray], width: float, rng: np.random.Generator,
                         shift_w: tuple[float, float], reach: float = 2.5,
                         reach_px: float = 12.0) -> list[np.ndarray]:
    """Move each end that meets another stroke to its centreline plus a random shift along the
    stroke's own end direction: overshoot ticks and ends stopping short, as drawn by hand.

    Ends within ``reach`` line widths (at least ``reach_px``: strokes that touch in the printed
    character, 3/109 of the box wide, still touch when drawn thin) of another stroke are moved;
    ends further away are left,
    so an arm beyond a meeting point is either a tick (≤ the largest shift) or longer than
    ``reach`` widths. In between, an overshoot and an intended short arm cannot be told apart
    even by eye, and the ground truth (arms of more than two widths) would be a coin toss.
    """
    out = [s.copy() for s in strokes]
    for i in range(len(out)):
        for which in (0, -1):
            s = out[i]
            if len(s) < 3:
                continue
            p = s[which]
            best: tuple[float, np.ndarray | None] = (np.inf, None)
            for j, o in enumerate(out):
                if j != i and len(o) >= 2:
                    d, q = _nearest_on(o, p)
                    if d < best[0]:
                        best = (d, q)
            if best[1] is None or best[0] > max(reach * width, reach_px):
                continue
            inner = s[min(len(s) - 1, 6)] if which == 0 else s[max(0, len(s) - 7)]
            t = p - inner
            t /= max(float(np.linalg.norm(t)), 1e-9)
            q = best[1] + t * rng.uniform(*shift_w) * width
            body = s if which == -1 else s[::-1]
            # drop the points beyond q's projection, then run straight to q
            keep = ((body - q) @ t) < -0.5
            body = body[keep] if keep.sum() >= 2 else body[:2]
            body = np.vstack([body, densify(np.array([body[-1], q]))[1:]])
            out[i] = body if which == -1 else body[::-1]
    return out


def varied_kanji_drawing(char: str, rng: np.random.Generator, size: int = 580,
                         variation: RenderVariation | None = None) -> SyntheticDrawing:
    """A KanjiVG character rendered as a new user's drawing would be: a random line width,
    ends that overshoot or stop short of the stroke they meet, a slight wobble and blur.
    The ground truth is the varied centrelines themselves."""
    v = variation or RenderVariation()
    width = float(rng.uniform(*v.width_px))
    strokes = _shift_touching_ends(kanji_strokes(char, size), width, rng, v.end_shift_w)
    amp = float(rng.uniform(*v.wobble_px))
    strokes = [densify(_wobble(densify(s), amp, rng)) for s in strokes]
    gray = render(strokes, (size, size), width)
    sigma = float(rng.uniform(*v.blur_sigma_px))
    if sigma > 0.05:
        gray = cv2.GaussianBlur(gray, (0, 0), sigma)
    return SyntheticDrawing(gray, strokes, true_junctions(strokes, width), width,
                            name=f"{char} w={width:.1f}")
