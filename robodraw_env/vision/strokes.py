"""Per-stroke measures of an execution: where each stroke was drawn, how wide, how far its
ends reach — what the faithful acceptance judges and what stroke-level corrections act on.

The thesis judges an execution by two whole-drawing figures (O_r/R_o and junction
connectivity, §5.2); they cannot say that a curve was drawn inside its target or that one
stroke is thinner than the rest. Here every stroke of the plan is measured along its own
target centreline: at each sample a cross-section normal to the stroke is read in both the
target and the executed ink, and the executed ink run nearest the centreline gives the
signed lateral deviation (its midpoint) and the executed width (its length). Samples near
junctions (other strokes cross the section), near the stroke's own ends (the round cap) and
where the target section is wider than the stroke (a blob, a stroke alongside) are left out.
The same section measures the target, so the width ratio carries no bias of the method.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planners.types import DrawingPlan, Stroke, arc_length, path_normals, station_coordinate
from robodraw_core.lru import LRU

EndKey = tuple[int, str]

#: samples every this many px along a stroke, and across it
ALONG_STEP_PX = 1.0
ACROSS_STEP_PX = 0.5


@dataclass(frozen=True)
class StrokeMeasureConfig:
    """How strokes are measured (the search widths are what the sim's largest deviation needs)."""

    stations: int = field(default=6, metadata={"range": (1, 32)})
    search_mm: float = field(default=2.5, metadata={"range": (0.1, 20.0)})  # beyond the half-width
    min_samples: int = field(default=6, metadata={"range": (1, 1000)})  # fewer: not measured
    station_min_samples: int = field(default=3, metadata={"range": (1, 1000)})
    blob_ratio: float = field(default=1.6, metadata={"range": (1.0, 10.0)})


@dataclass
class StrokeMeasure:
    """One stroke of one execution, in target px (signs: + along the stroke's normal
    ``(-t_y, t_x)``, :func:`planners.types.path_normals`)."""

    stroke_id: int
    length_px: float
    samples: int  # cross-sections that could be judged
    coverage: float  # of those, the fraction where the execution has ink
    width_px: float  # median executed width (0 when nothing was found)
    target_width_px: float  # median target width, the same section
    lateral_px: np.ndarray  # (K,) median signed deviation per station; NaN where unmeasured
    deviation_p95_px: float  # 95th percentile of |deviation| over the inked sections
    deviation_mean_px: float

    @property
    def measured(self) -> bool:
        return bool(self.samples > 0 and self.target_width_px > 0)

    @property
    def width_ratio(self) -> float:
        return self.width_px / self.target_width_px if self.target_width_px > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"stroke": self.stroke_id, "length_px": round(self.length_px, 2),
                "samples": self.samples, "coverage": round(self.coverage, 4),
                "width_px": round(self.width_px, 3),
                "target_width_px": round(self.target_width_px, 3),
                "lateral_px": [None if not np.isfinite(v) else round(float(v), 3)
                               for v in self.lateral_px],
                "deviation_p95_px": round(self.deviation_p95_px, 3),
                "deviation_mean_px": round(self.deviation_mean_px, 3)}


@dataclass
class EndError:
    """A free stroke end: how far the execution stops short of the target's ink tip
    (``short_px``) or runs past it (``over_px``), along the stroke, in px."""

    short_px: float
    over_px: float

    @property
    def signed_px(self) -> float:
        """Past the tip positive, short of it negative."""
        return self.over_px if self.over_px > 0 else -self.short_px


def sample_mask(mask: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """``mask`` at the nearest pixel of each point (0 / False outside the image)."""
    yi, xi, ok = mask_pixels(mask.shape, pts)
    v = mask[yi, xi]
    return v & ok if v.dtype == bool else v * ok


def _central_runs(ink: np.ndarray, offsets: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per row of ``ink`` (M, L): the run of ink nearest the row's centre offset 0 —
    (found, centre offset, width, clipped at the search edge)."""
    m, n = ink.shape
    idx = np.arange(n)
    dist = np.where(ink, np.abs(offsets)[None, :], np.inf)
    j = np.argmin(dist, axis=1)
    found = np.isfinite(dist[np.arange(m), j])
    last_zero = np.maximum.accumulate(np.where(~ink, idx[None, :], -1), axis=1)
    next_zero = np.minimum.accumulate(np.where(~ink, idx[None, :], n)[:, ::-1], axis=1)[:, ::-1]
    lo = last_zero[np.arange(m), j] + 1
    hi = next_zero[np.arange(m), j] - 1
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    centre = 0.5 * (offsets[lo] + offsets[hi])
    width = (hi - lo + 1) * (offsets[1] - offsets[0] if n > 1 else 1.0)
    clipped = (lo == 0) | (hi == n - 1)
    return found, centre, width, clipped


def resample_polyline(poly: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points every ``step`` px along ``poly`` and their arc length from its start."""
    if len(poly) < 2:
        return poly.copy(), np.zeros(len(poly))
    cum = arc_length(poly)
    if cum[-1] <= 0:
        return poly[:1].copy(), np.zeros(1)
    s = np.arange(0.0, cum[-1] + 1e-9, step)
    return np.stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])], 1), s


@dataclass(frozen=True)
class _Sections:
    """The target's side of one stroke's cross-sections — the same at every execution of an
    episode (the plan's centreline and the target do not change), so computed once."""

    pixels: tuple[np.ndarray, np.ndarray, np.ndarray]  # (y, x, inside) of every section sample
    offsets: np.ndarray
    valid: np.ndarray  # the sections that can be judged
    t_centre: np.ndarray
    target_w: float
    station: np.ndarray
    wt: float


_SECTIONS: LRU[tuple[float, _Sections | None]] = LRU(512)


def _sections(target: np.ndarray, target_key: bytes, stroke: Stroke, target_width_px: float,
              px_per_mm: float, avoid: np.ndarray, cfg: StrokeMeasureConfig
              ) -> tuple[float, _Sections | None]:
    """The stroke's length and its judged cross-sections on the target (``None``: too short
    or too few to measure), cached by everything they depend on."""
    key = hashlib.blake2b(b"".join([
        target_key, np.ascontiguousarray(stroke.points, float).tobytes(), bytes([stroke.closed]),
        np.array([target_width_px, px_per_mm], float).tobytes(),
        np.ascontiguousarray(avoid, float).tobytes(), repr(cfg).encode()]), digest_size=16).digest()

    def make() -> tuple[float, _Sections | None]:
        points = np.asarray(stroke.points, float)
        pts, s = resample_polyline(points, ALONG_STEP_PX)
        total = float(arc_length(points)[-1])
        return total, (None if total < 2.0 or len(pts) < 3 else _judged_sections(
            target, stroke, pts, s, total, target_width_px, px_per_mm, avoid, cfg))

    return _SECTIONS.get_or_make(key, make)


def _judged_sections(target: np.ndarray, stroke: Stroke, pts: np.ndarray, s: np.ndarray,
                     total: float, target_width_px: float, px_per_mm: float,
                     avoid: np.ndarray, cfg: StrokeMeasureConfig) -> _Sections | None:
    wt = max(float(target_width_px), 1.0)
    normals = path_normals(pts, span_px=max(3.0, 0.75 * wt))
    half_range = 0.5 * wt + cfg.search_mm * px_per_mm
    offsets = np.arange(-half_range, half_range + 1e-9, ACROSS_STEP_PX)
    grid = pts[:, None, :] + offsets[None, :, None] * normals[:, None, :]
    pixels = mask_pixels(target.shape, grid)
    t_found, t_centre, t_width, t_clip = _central_runs(target[pixels[0], pixels[1]] & pixels[2],
                                                       offsets)
    cap = 0.5 * wt + 1.0
    valid = t_found & ~t_clip & (np.abs(t_centre) <= 0.5 * wt + 1.0)
    if not stroke.closed:
        valid &= (s >= cap) & (s <= total - cap)
    if len(avoid):
        d = np.linalg.norm(pts[:, None, :] - avoid[None, :, :2], axis=2)
        valid &= ~np.any(d < avoid[None, :, 2] + wt + 1.0, axis=1)
    if valid.sum() >= cfg.min_samples:
        med_t = float(np.median(t_width[valid]))
        valid &= t_width <= cfg.blob_ratio * med_t
    out = None
    if int(valid.sum()) >= cfg.min_samples:
        k = cfg.stations
        out = _Sections(pixels=pixels, offsets=offsets, valid=valid, t_centre=t_centre,
                        target_w=float(np.median(t_width[valid])), wt=wt,
                        station=np.minimum((station_coordinate(pts) * k).astype(int), k - 1))
    return out


def mask_pixels(shape: tuple[int, ...], pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nearest pixel of each point and whether it is inside the image (``sample_mask``'s
    lookup, kept to read other masks at the same points)."""
    h, w = shape
    x, y = pts[..., 0], pts[..., 1]
    ok = (x > -0.5) & (x < w - 0.5) & (y > -0.5) & (y < h - 0.5)
    # np.minimum/np.maximum: np.clip's result on integers, without its per-call overhead
    xi = np.minimum(np.maximum(np.rint(x).astype(np.intp), 0), w - 1)
    yi = np.minimum(np.maximum(np.rint(y).astype(np.intp), 0), h - 1)
    return yi, xi, ok


def measure_stroke(target: np.ndarray, executed: np.ndarray, stroke: Stroke,
                   target_width_px: float, px_per_mm: float, avoid: np.ndarray,
                   cfg: StrokeMeasureConfig, target_key: bytes | None = None) -> StrokeMeasure:
    """Cross-sections of one stroke on the bool masks ``target`` and ``executed``; ``avoid``
    (n, 3) the junction centres and radii to skip; ``target_key`` identifies ``target`` for
    the cache of its side (hashed here when not given)."""
    k = cfg.stations
    if target_key is None:
        target_key = mask_key(target)
    total, sec = _sections(target, target_key, stroke, target_width_px, px_per_mm, avoid, cfg)
    if sec is None:
        return StrokeMeasure(stroke.id, total, 0, 0.0, 0.0, 0.0, np.full(k, np.nan), 0.0, 0.0)
    yi, xi, ok = sec.pixels
    e_found, e_centre, e_width, e_clip = _central_runs(executed[yi, xi] & ok, sec.offsets)
    valid, n = sec.valid, int(sec.valid.sum())
    hit = valid & e_found
    # the deviation of the executed run from the target's own section centre
    dev = e_centre - sec.t_centre
    widths = e_width[hit & ~e_clip]
    lateral = np.full(k, np.nan)
    for i in range(k):
        sel = hit & (sec.station == i)
        if sel.sum() >= cfg.station_min_samples:
            lateral[i] = float(np.median(dev[sel]))
    # the executed centreline as a curve: a running median over one target width along the
    # stroke takes out the half-pixel steps of a binarised edge, not a bend of the stroke
    absdev = np.abs(_running_median(dev[hit], max(1, int(round(sec.wt / ALONG_STEP_PX)) | 1)))
    return StrokeMeasure(
        stroke_id=stroke.id, length_px=total, samples=n, coverage=float(hit.sum()) / n,
        width_px=float(np.median(widths)) if len(widths) else 0.0, target_width_px=sec.target_w,
        lateral_px=lateral,
        deviation_p95_px=float(np.percentile(absdev, 95)) if len(absdev) else 0.0,
        deviation_mean_px=float(np.mean(absdev)) if len(absdev) else 0.0)


def mask_key(mask: np.ndarray) -> bytes:
    """A digest of a bool mask and its shape (cache keys)."""
    return hashlib.blake2b(np.packbits(mask).tobytes() + bytes(str(mask.shape), "ascii"),
                           digest_size=16).digest()


def _running_median(x: np.ndarray, window: int) -> np.ndarray:
    """Median of ``x`` over a centred window of ``window`` samples (edges: what exists)."""
    if len(x) == 0 or window <= 1:
        return x
    from scipy.ndimage import median_filter

    return median_filter(x, size=min(window, len(x) | 1), mode="nearest")


def _corridor(mask: np.ndarray, path: np.ndarray, normals: np.ndarray, half: float
              ) -> np.ndarray:
    """Whether ``mask`` has ink on the section of ±``half`` px across each path point."""
    offs = np.arange(-half, half + 1e-9, ACROSS_STEP_PX)
    grid = path[:, None, :] + offs[None, :, None] * normals[:, None, :]
    return sample_mask(mask, grid).any(axis=1)


@dataclass(frozen=True)
class _EndGeometry:
    """The target's side of one free end's measure: the outward ray, where the target's tip
    is on it and how far out an overshoot may be counted, and the inward path with its
    section pixels — the same at every execution of an episode, so computed once."""

    steps: np.ndarray
    ray_pixels: tuple[np.ndarray, np.ndarray, np.ndarray]  # sections ±wt/2 across the ray
    k: int  # the first ray point off the target's tip corridor
    tip: float
    limit: int
    path_len: int
    path_pixels: tuple[np.ndarray, np.ndarray, np.ndarray] | None  # inward sections ±wt/2


_ENDS: LRU[_EndGeometry] = LRU(2048)


def _section_pixels(shape: tuple[int, ...], path: np.ndarray, normals: np.ndarray,
                    half: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_corridor``'s sample pixels, to read any mask of ``shape`` on the same sections."""
    offs = np.arange(-half, half + 1e-9, ACROSS_STEP_PX)
    return mask_pixels(shape, path[:, None, :] + offs[None, :, None] * normals[:, None, :])


def _any_on(mask: np.ndarray, pixels: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """Per section: whether ``mask`` has ink at any of its pixels (``_corridor``'s answer)."""
    yi, xi, ok = pixels
    return (mask[yi, xi] & ok).any(axis=1)


def _end_geometry(target: np.ndarray, target_key: bytes, stroke: Stroke, which: str,
                  wt: float, px_per_mm: float, search_mm: float) -> _EndGeometry:
    key = hashlib.blake2b(b"".join([
        target_key, np.ascontiguousarray(stroke.points, float).tobytes(), which.encode(),
        np.array([wt, px_per_mm, search_mm], float).tobytes()]), digest_size=16).digest()
    return _ENDS.get_or_make(key, lambda: _measure_end_geometry(target, stroke, which, wt,
                                                                px_per_mm, search_mm))


def _measure_end_geometry(target: np.ndarray, stroke: Stroke, which: str, wt: float,
                          px_per_mm: float, search_mm: float) -> _EndGeometry:
    e = stroke.start if which == "start" else stroke.end
    t = stroke.outward_tangent(which)
    nrm = np.array([-t[1], t[0]])
    reach = 0.5 * wt + 2.0 * search_mm * px_per_mm  # overshoot is told up to 2 x search
    steps = np.arange(0.0, reach + 1e-9, 0.5)
    ray = e[None] + steps[:, None] * t[None]
    nr = np.tile(nrm, (len(ray), 1))
    on_t = _corridor(target, ray, nr, 0.25 * wt)
    k = int(np.argmin(on_t)) if not on_t.all() else len(on_t)
    tip = float(steps[max(k - 1, 0)])
    i0 = max(k - 1, 0)
    # the sections ±wt/2 across the ray, read on the target here and on every execution later
    ray_pixels = _section_pixels(target.shape, ray, nr, 0.5 * wt)
    # where the target has ink again further out (another stroke), ink there is that
    # stroke's: the overshoot is counted up to half a width before it
    again = np.flatnonzero(_any_on(target, ray_pixels)[k:])
    limit = len(steps) if len(again) == 0 else max(i0 + 1, k + int(again[0]) - int(wt))
    inward = stroke.points if which == "start" else stroke.points[::-1]
    path, _ = resample_polyline(np.vstack([(e + tip * t)[None], inward]), 0.5)
    path_pixels = (None if len(path) < 2 else
                   _section_pixels(target.shape, path, path_normals(path, max(3.0, 0.75 * wt)),
                                   0.5 * wt))
    return _EndGeometry(steps=steps, ray_pixels=ray_pixels, k=k, tip=tip, limit=limit,
                        path_len=len(path), path_pixels=path_pixels)


def end_error(target: np.ndarray, executed: np.ndarray, stroke: Stroke, which: str,
              target_width_px: float, px_per_mm: float, search_mm: float,
              target_key: bytes | None = None) -> EndError:
    """A free end against the target's ink tip, measured in a corridor one target width wide
    (so a laterally displaced stroke still has its end found). The target's side is cached
    by ``target_key`` (hashed here when not given)."""
    wt = max(float(target_width_px), 1.0)
    g = _end_geometry(target, mask_key(target) if target_key is None else target_key, stroke,
                      which, wt, px_per_mm, search_mm)
    # past the tip: the executed ink continuing outward from the tip without a break
    i0 = max(g.k - 1, 0)
    beyond = _any_on(executed, g.ray_pixels)
    if beyond[i0]:
        run = beyond[i0:g.limit]
        stop = int(np.argmin(run)) if not run.all() else len(run)
        return EndError(short_px=0.0, over_px=max(0.0, float(g.steps[i0 + stop - 1]) - g.tip))
    # short of it: from the tip inward along the stroke to the first executed ink
    if g.path_pixels is None:
        return EndError(short_px=0.0, over_px=0.0)
    hit = np.flatnonzero(_any_on(executed, g.path_pixels))
    short = float(g.path_len * 0.5) if len(hit) == 0 else float(hit[0]) * 0.5
    return EndError(short_px=short, over_px=0.0)


def measure_strokes(target: np.ndarray, executed: np.ndarray, plan: DrawingPlan,
                    target_width_px: float, cfg: StrokeMeasureConfig | None = None
                    ) -> tuple[dict[int, StrokeMeasure], dict[EndKey, EndError]]:
    """Every stroke's measure and every free end's error (free: at a ``free_end`` node, or at
    no node at all)."""
    cfg = cfg or StrokeMeasureConfig()
    ppm = float(plan.px_per_mm)
    avoid = np.array([[j.xy[0], j.xy[1], j.radius] for j in plan.junctions
                      if j.kind == "junction"], float).reshape(-1, 3)
    target = np.asarray(target, bool)
    executed = np.asarray(executed, bool)
    tkey = mask_key(target)
    strokes = {s.id: measure_stroke(target, executed, s, target_width_px, ppm, avoid, cfg, tkey)
               for s in plan.strokes}
    free = {(sid, e) for j in plan.junctions if j.kind == "free_end" for sid, e in j.ends}
    ends: dict[EndKey, EndError] = {}
    for s in plan.strokes:
        if s.closed:
            continue
        for which, node in (("start", s.start_node), ("end", s.end_node)):
            if node is not None and (s.id, which) not in free:
                continue
            m = strokes[s.id]
            w = m.target_width_px if m.measured else target_width_px
            ends[(s.id, which)] = end_error(target, executed, s, which, w, ppm, cfg.search_mm,
                                             tkey)
    return strokes, ends
