"""Core data types shared by the planners, the env, the agents and the hardware executor.

Plain dataclasses with explicit units and a JSON round-trip. Coordinates are target-image
pixels (x right, y down) unless a name says ``_mm``. Depth ``z`` is in mm: 0 touches the paper,
negative presses the brush into it (the thesis's convention, z = 0 → −1.8 mm in case 1).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from robodraw_core.errors import InputError

EndName = Literal["start", "end"]
NodeKind = Literal["junction", "free_end"]
PLAN_FORMAT = "robodraw.plan/1"


def _arr(a: Any, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    out = np.asarray(a, dtype=np.float64)
    if shape_tail and (out.ndim != 1 + len(shape_tail) or out.shape[1:] != shape_tail):
        raise ValueError(f"expected an array of shape (N, {', '.join(map(str, shape_tail))}), "
                         f"got {out.shape}")
    return out


@dataclass
class Drawing:
    """A target drawing: binary ink mask (True = ink) and its physical scale."""

    ink: np.ndarray
    px_per_mm: float = 1.0 / 0.3
    source: str = ""
    gray: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.ink = np.asarray(self.ink).astype(bool)
        if self.ink.ndim != 2:
            raise ValueError(f"Drawing.ink must be 2-D, got shape {self.ink.shape}")
        if not self.px_per_mm > 0:
            raise ValueError(f"Drawing.px_per_mm must be > 0, got {self.px_per_mm}")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.ink.shape[0]), int(self.ink.shape[1]))

    @property
    def size_mm(self) -> tuple[float, float]:
        """(width, height) in mm."""
        h, w = self.shape
        return (w / self.px_per_mm, h / self.px_per_mm)


@dataclass
class Stroke:
    """One pen-down polyline, drawn from ``points[0]`` to ``points[-1]``.

    ``z_mm`` is one depth or one per point. ``rotation_deg``/``pitch_deg`` are the brush's
    z-rotation and pitch per point (5-DOF robots); ``None`` means neutral. ``start_node`` and
    ``end_node`` are the ids of the nodes (junctions or free ends) at its two ends.
    ``start_tangent``/``end_tangent`` are unit vectors pointing *outward* from the stroke at
    each end, estimated from a Bezier fit (thesis §3.4): elongation follows them (§5.2B).

    Stroke-level corrections (the faithful task): ``dz_mm`` is added to this stroke's depth
    on top of the plan's global z; ``lateral_mm`` is a displacement of the path normal to it
    (mm, positive along ``(-t_y, t_x)``: to the right of the drawing direction as seen on
    the page, whose y axis points down; see :func:`path_normals`) at K stations along the stroke (station k at ``(k + 0.5) / K`` of
    :func:`station_coordinate`: arc length with bends weighted up), interpolated smoothly
    between them (see :func:`lateral_profile`).
    """

    id: int
    points: np.ndarray
    z_mm: float | np.ndarray = 0.0
    rotation_deg: np.ndarray | None = None
    pitch_deg: np.ndarray | None = None
    start_node: int | None = None
    end_node: int | None = None
    closed: bool = False
    width_px: float = 0.0
    start_tangent: np.ndarray | None = None
    end_tangent: np.ndarray | None = None
    dz_mm: float = 0.0
    lateral_mm: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.points = _arr(self.points, (2,))
        self.dz_mm = float(self.dz_mm)
        if self.lateral_mm is not None:
            self.lateral_mm = _arr(self.lateral_mm).reshape(-1)
            if not np.all(np.isfinite(self.lateral_mm)):
                raise ValueError(f"stroke {self.id}: lateral_mm must be finite")
        if len(self.points) < 1:
            raise ValueError(f"stroke {self.id}: needs at least one point")
        if not np.isscalar(self.z_mm):
            self.z_mm = _arr(self.z_mm)
            if self.z_mm.shape != (len(self.points),):
                raise ValueError(f"stroke {self.id}: z_mm has {self.z_mm.shape[0]} values "
                                 f"for {len(self.points)} points")
        else:
            self.z_mm = float(self.z_mm)
        for name in ("rotation_deg", "pitch_deg"):
            v = getattr(self, name)
            if v is not None:
                v = _arr(v)
                if v.shape != (len(self.points),):
                    raise ValueError(f"stroke {self.id}: {name} needs one value per point")
                setattr(self, name, v)
        for name in ("start_tangent", "end_tangent"):
            v = getattr(self, name)
            if v is not None:
                setattr(self, name, _arr(v).reshape(2))

    @property
    def length_px(self) -> float:
        if len(self.points) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    @property
    def start(self) -> np.ndarray:
        return self.points[0]

    @property
    def end(self) -> np.ndarray:
        return self.points[-1]

    def outward_tangent(self, which: EndName) -> np.ndarray:
        """Unit vector leaving the stroke at ``which`` end (stored Bezier estimate or chord)."""
        stored = self.start_tangent if which == "start" else self.end_tangent
        if stored is not None and np.linalg.norm(stored) > 0:
            return stored / np.linalg.norm(stored)
        pts = self.points if which == "end" else self.points[::-1]
        if len(pts) < 2:
            return np.array([1.0, 0.0])
        # chord over the last few pixels: a fallback only, the planners store Bezier tangents
        k = min(len(pts) - 1, 5)
        d = pts[-1] - pts[-1 - k]
        n = np.linalg.norm(d)
        return d / n if n > 0 else np.array([1.0, 0.0])

    def z_per_point(self) -> np.ndarray:
        if np.isscalar(self.z_mm):
            return np.full(len(self.points), float(self.z_mm))
        return np.asarray(self.z_mm, dtype=np.float64)

    def reversed(self) -> Stroke:
        """The same stroke drawn the other way (tangents and nodes swapped)."""
        return Stroke(
            id=self.id,
            points=self.points[::-1].copy(),
            z_mm=self.z_mm if np.isscalar(self.z_mm) else np.asarray(self.z_mm)[::-1].copy(),
            rotation_deg=None if self.rotation_deg is None else self.rotation_deg[::-1].copy(),
            pitch_deg=None if self.pitch_deg is None else self.pitch_deg[::-1].copy(),
            start_node=self.end_node,
            end_node=self.start_node,
            closed=self.closed,
            width_px=self.width_px,
            start_tangent=self.end_tangent,
            end_tangent=self.start_tangent,
            dz_mm=self.dz_mm,
            # the stations run the other way, and the left normal flips with the direction
            lateral_mm=None if self.lateral_mm is None else -self.lateral_mm[::-1].copy(),
        )

    def to_dict(self, exact: bool = False) -> dict[str, Any]:
        """JSON-ready; rounded for a compact file unless ``exact`` (a run's resume state:
        the restored plan must be the plan, to the last bit)."""
        def r(a: Any, n: int) -> Any:
            return np.asarray(a, float).tolist() if exact else np.round(a, n).tolist()

        d: dict[str, Any] = {
            "id": self.id,
            "points": r(self.points, 3),
            "z_mm": self.z_mm if np.isscalar(self.z_mm) else r(self.z_mm, 4),
            "start_node": self.start_node,
            "end_node": self.end_node,
            "closed": self.closed,
            "width_px": float(self.width_px) if exact else round(float(self.width_px), 3),
        }
        for name in ("rotation_deg", "pitch_deg", "start_tangent", "end_tangent", "lateral_mm"):
            v = getattr(self, name)
            if v is not None:
                d[name] = r(v, 5)
        if self.dz_mm:
            d["dz_mm"] = float(self.dz_mm) if exact else round(self.dz_mm, 5)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Stroke:
        return cls(
            id=int(d["id"]),
            points=d["points"],
            z_mm=d.get("z_mm", 0.0),
            rotation_deg=d.get("rotation_deg"),
            pitch_deg=d.get("pitch_deg"),
            start_node=d.get("start_node"),
            end_node=d.get("end_node"),
            closed=bool(d.get("closed", False)),
            width_px=float(d.get("width_px", 0.0)),
            start_tangent=d.get("start_tangent"),
            end_tangent=d.get("end_tangent"),
            dz_mm=float(d.get("dz_mm", 0.0)),
            lateral_mm=d.get("lateral_mm"),
        )


@dataclass
class Junction:
    """A node of the drawing graph: a junction of strokes, or a free stroke end.

    ``radius`` is the maximum-inscribed-circle radius (px) at the junction (thesis §3.3);
    ``ends`` lists the stroke ends that meet here as ``(stroke_id, "start"|"end")``. A free
    end (``kind="free_end"``) has exactly one; the thesis elongates an uncovered end too.
    """

    id: int
    xy: np.ndarray
    radius: float
    kind: NodeKind = "junction"
    ends: list[tuple[int, EndName]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.xy = _arr(self.xy).reshape(2)
        self.radius = float(self.radius)
        self.ends = [(int(s), e) for s, e in self.ends]
        for _, e in self.ends:
            if e not in ("start", "end"):
                raise ValueError(f"junction {self.id}: stroke end must be 'start' or 'end', got {e!r}")

    def to_dict(self, exact: bool = False) -> dict[str, Any]:
        return {"id": self.id,
                "xy": (np.asarray(self.xy, float) if exact else np.round(self.xy, 3)).tolist(),
                "radius": float(self.radius) if exact else round(self.radius, 3),
                "kind": self.kind, "ends": [[s, e] for s, e in self.ends]}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Junction:
        return cls(id=int(d["id"]), xy=d["xy"], radius=float(d["radius"]),
                   kind=d.get("kind", "junction"), ends=[tuple(x) for x in d.get("ends", [])])


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative arc length (px) at each point of a polyline, 0 at its start."""
    pts = np.asarray(points, float)
    if len(pts) < 2:
        return np.zeros(len(pts))
    return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]


def path_normals(points: np.ndarray, span_px: float = 3.0) -> np.ndarray:
    """Unit normals ``(-t_y, t_x)`` of a polyline (the tangent turned +90°: with the image's
    y axis down, to the right of the drawing direction as seen on the page), the tangent
    taken over ±``span_px`` of arc (a pixel-stepped skeleton's direction jumps by 45°)."""
    pts = np.asarray(points, float)
    s = arc_length(pts)
    if len(pts) < 2 or s[-1] <= 0:
        return np.tile([0.0, 1.0], (len(pts), 1))
    lo = np.searchsorted(s, s - span_px, side="left")
    hi = np.minimum(np.searchsorted(s, s + span_px, side="right") - 1, len(pts) - 1)
    t = pts[hi] - pts[lo]
    n = np.linalg.norm(t, axis=1, keepdims=True)
    t = np.where(n > 1e-9, t / np.maximum(n, 1e-9), [1.0, 0.0])
    return np.stack([-t[:, 1], t[:, 0]], axis=1)


def lateral_profile(stations: np.ndarray, s_frac: np.ndarray) -> np.ndarray:
    """The displacement at arc fractions ``s_frac`` (0..1) of a stroke whose K station values
    sit at ``(k + 0.5) / K``: smoothstep between neighbouring stations (continuous, with a
    continuous slope), held flat beyond the first and last (a correction is a smooth
    bend of the path, never a kink)."""
    u = np.asarray(stations, float).reshape(-1)
    k = len(u)
    f = np.asarray(s_frac, float)
    if k == 0:
        return np.zeros_like(f)
    if k == 1:
        return np.full_like(f, u[0])
    x = np.clip(f * k - 0.5, 0.0, k - 1.0)
    i = np.minimum(np.floor(x).astype(int), k - 2)
    t = x - i
    w = t * t * (3.0 - 2.0 * t)
    return u[i] * (1.0 - w) + u[i + 1] * w


def _trim_mask(points: np.ndarray, start_px: float, end_px: float) -> np.ndarray:
    """Which points remain when ``start_px`` / ``end_px`` of arc are cut off the two ends (at
    least the two points around the middle of the remaining arc stay)."""
    s = arc_length(points)
    total = float(s[-1]) if len(s) else 0.0
    lo, hi = start_px, total - end_px
    if hi - lo < 2.0:  # never trimmed away: keep 2 px around the midpoint of what is asked
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 1.0, mid + 1.0
    keep = (s >= lo - 1e-9) & (s <= hi + 1e-9)
    if keep.sum() < 2:
        i = int(np.clip(np.searchsorted(s, 0.5 * (lo + hi)), 1, len(s) - 1))
        keep[:] = False
        keep[i - 1:i + 1] = True
    return keep


def station_coordinate(points: np.ndarray) -> np.ndarray:
    """Where each point lies in station units, 0 at the start and 1 at the end: arc length
    plus the turning of the stroke (``L / π`` px per radian), so that a bend — where a brush
    cuts inside and a correction is needed — gets stations of its own while a straight run
    shares few. The measurement and the plan use the same coordinate, so the offset at
    station k is applied where the deviation at station k was measured."""
    pts = np.asarray(points, float)
    s = arc_length(pts)
    total = float(s[-1]) if len(s) else 0.0
    if len(pts) < 3 or total <= 0:
        return s / total if total > 0 else np.zeros(len(pts))
    n = path_normals(pts, span_px=3.0)
    ang = np.unwrap(np.arctan2(n[:, 1], n[:, 0]))
    turn = np.r_[0.0, np.cumsum(np.abs(np.diff(ang)))]
    u = s + (total / np.pi) * turn
    return u / u[-1]


def offset_path(points: np.ndarray, stations_px: np.ndarray) -> np.ndarray:
    """``points`` displaced along their normals (:func:`path_normals`) by the station profile (px)."""
    pts = np.asarray(points, float)
    return pts + path_normals(pts) * lateral_profile(stations_px,
                                                     station_coordinate(pts))[:, None]


@dataclass
class TrajectoryStroke:
    """What an executor draws: a polyline with per-point depth and brush angles (mm, deg)."""

    stroke_id: int
    points: np.ndarray  # (N, 2) target-image px
    z_mm: np.ndarray  # (N,)
    rotation_deg: np.ndarray | None = None
    pitch_deg: np.ndarray | None = None


@dataclass
class DrawingPlan:
    """Strokes in execution order, the nodes where they meet, and the current corrections.

    ``elongation_px`` maps ``(stroke_id, "start"|"end")`` to how far that end is extended
    along its outward tangent; ``z_offset_mm`` is added to every stroke's depth.
    """

    image_shape: tuple[int, int]
    px_per_mm: float
    strokes: list[Stroke]
    junctions: list[Junction] = field(default_factory=list)
    elongation_px: dict[tuple[int, EndName], float] = field(default_factory=dict)
    z_offset_mm: float = 0.0
    source: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    # --- lookups -------------------------------------------------------------------------
    def stroke_by_id(self, sid: int) -> Stroke:
        for s in self.strokes:
            if s.id == sid:
                return s
        raise KeyError(f"no stroke with id {sid}")

    def junction_by_id(self, jid: int) -> Junction:
        for j in self.junctions:
            if j.id == jid:
                return j
        raise KeyError(f"no junction with id {jid}")

    @property
    def size_mm(self) -> tuple[float, float]:
        h, w = self.image_shape
        return (w / self.px_per_mm, h / self.px_per_mm)

    # --- corrections -----------------------------------------------------------------------
    def elongate(self, sid: int, which: EndName, dl_px: float, floor_px: float = 0.0) -> None:
        """Extend (or, down to ``floor_px`` < 0, trim) a stroke end by ``dl_px``. The thesis
        only elongates (floor 0: never shorter than planned); the faithful task may trim an end
        that the brush carries past its tip."""
        key = (int(sid), which)
        self.elongation_px[key] = max(min(0.0, float(floor_px)),
                                      self.elongation_px.get(key, 0.0) + float(dl_px))

    def elongate_node(self, jid: int, dl_px: float) -> None:
        """Elongate every stroke end that meets at node ``jid`` by ``dl_px``."""
        for sid, which in self.junction_by_id(jid).ends:
            self.elongate(sid, which, dl_px)

    def copy(self) -> DrawingPlan:
        return DrawingPlan.from_dict(self.to_dict())

    # --- geometry --------------------------------------------------------------------------
    def pen_up_px(self) -> float:
        """Plain (not squared: docs/thesis-errata.md §4 on Eqn 3.6) pen-up travel between strokes, px."""
        total = 0.0
        for a, b in zip(self.strokes[:-1], self.strokes[1:]):
            total += float(np.linalg.norm(b.start - a.end))
        return total

    def trajectories(self) -> list[TrajectoryStroke]:
        """Executable polylines: lateral offsets displace the path, elongations extend it along
        the outward tangents, the global z offset and each stroke's own Δz are added."""
        out: list[TrajectoryStroke] = []
        for s in self.strokes:
            pts = s.points
            if s.lateral_mm is not None and np.any(s.lateral_mm) and len(pts) >= 2:
                pts = offset_path(pts, s.lateral_mm * self.px_per_mm)
            z = s.z_per_point() + self.z_offset_mm + s.dz_mm
            rot, pitch = s.rotation_deg, s.pitch_deg
            l0 = self.elongation_px.get((s.id, "start"), 0.0)
            l1 = self.elongation_px.get((s.id, "end"), 0.0)
            if not s.closed and (l0 < 0 or l1 < 0):  # trimmed ends (never below 2 px left)
                keep = _trim_mask(pts, max(-l0, 0.0), max(-l1, 0.0))
                pts = pts[keep]
                z = z[keep]
                rot = None if rot is None else rot[keep]
                pitch = None if pitch is None else pitch[keep]
            if not s.closed and (l0 > 0 or l1 > 0):
                pre = [pts[0] + s.outward_tangent("start") * l0] if l0 > 0 else []
                post = [pts[-1] + s.outward_tangent("end") * l1] if l1 > 0 else []
                pts = np.vstack(pre + [pts] + post)
                z = np.concatenate([z[:1]] * len(pre) + [z] + [z[-1:]] * len(post))
                if rot is not None:
                    rot = np.concatenate([rot[:1]] * len(pre) + [rot] + [rot[-1:]] * len(post))
                if pitch is not None:
                    pitch = np.concatenate([pitch[:1]] * len(pre) + [pitch] + [pitch[-1:]] * len(post))
            out.append(TrajectoryStroke(s.id, np.asarray(pts, float), np.asarray(z, float), rot, pitch))
        return out

    # --- serialisation ---------------------------------------------------------------------
    def to_dict(self, exact: bool = False) -> dict[str, Any]:
        """JSON-ready (``robodraw plan --out``); ``exact`` keeps every float unrounded (what a
        resume restores)."""
        return {
            "format": PLAN_FORMAT,
            "image_shape": list(self.image_shape),
            "px_per_mm": self.px_per_mm,
            "source": self.source,
            "z_offset_mm": self.z_offset_mm,
            "strokes": [s.to_dict(exact) for s in self.strokes],
            "junctions": [j.to_dict(exact) for j in self.junctions],
            "elongation_px": [[sid, e, float(v) if exact else round(v, 4)]
                              for (sid, e), v in sorted(self.elongation_px.items())],
            "pen_up_px": round(self.pen_up_px(), 3),
            "meta": self.meta,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], source: str = "plan") -> DrawingPlan:
        try:
            if d.get("format", PLAN_FORMAT) != PLAN_FORMAT:
                raise InputError(f"{source}: format is {d.get('format')!r}, expected {PLAN_FORMAT!r}")
            return cls(
                image_shape=(int(d["image_shape"][0]), int(d["image_shape"][1])),
                px_per_mm=float(d["px_per_mm"]),
                strokes=[Stroke.from_dict(s) for s in d["strokes"]],
                junctions=[Junction.from_dict(j) for j in d.get("junctions", [])],
                elongation_px={(int(sid), e): float(v) for sid, e, v in d.get("elongation_px", [])},
                z_offset_mm=float(d.get("z_offset_mm", 0.0)),
                source=str(d.get("source", "")),
                meta=dict(d.get("meta", {})),
            )
        except InputError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise InputError(f"{source}: malformed plan: {type(exc).__name__}: {exc}") from None

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict()), encoding="utf-8")

    @classmethod
    def load(cls, path: str | Path) -> DrawingPlan:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"{p}: plan file not found")
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"{p}: malformed JSON: {exc}") from None
        if not isinstance(d, dict):
            raise InputError(f"{p}: expected a JSON object, got {type(d).__name__}")
        return cls.from_dict(d, source=str(p))
