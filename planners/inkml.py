"""Direct hand input (thesis §2.2, Fig 2.4–2.5): pen recordings → an executable ``DrawingPlan``.

Reads W3C InkML (``<trace>`` elements with the channels of their ``<traceFormat>``: X, Y, F
pressure, OTx/OTy tilt or OA/OE azimuth/elevation, T time; explicit ``!``, first-difference
``'`` and second-difference ``"`` encodings; ``*`` repeats) and a simple CSV (header row; see
:func:`read_csv`). Each trace becomes one stroke: positions converted to mm from the channel
units, resampled uniformly in time (``resample_ms``, the tablet's 5 ms), pressure mapped to depth
as in §7.3 (one pressure unit → ``mm_per_pressure_unit`` = 1 mm, pressing = negative z), tilt
to brush pitch (angle from vertical) and z-rotation (azimuth) where present.

Physical size: the plan's pixels are ``px_per_mm`` per mm of the recording (default 0.3 mm/px,
the thesis's case 1); the drawing's bounding box is shifted to ``margin_mm`` from the top-left
corner and ``image_shape`` covers it plus the margin, so ``plan.size_mm`` is the sheet area the
drawing needs and one recorded millimetre is drawn as one millimetre.
"""

from __future__ import annotations

import csv
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from planners.types import DrawingPlan, Junction, Stroke
from robodraw_core.errors import InputError

_MM_PER_UNIT: dict[str, float] = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4, "pt": 25.4 / 72,
                                  "himetric": 0.01, "um": 0.001}
_ANGLE_UNITS: dict[str, float] = {"deg": 1.0, "degree": 1.0, "rad": 180.0 / np.pi}
_TIME_UNITS: dict[str, float] = {"ms": 1.0, "s": 1000.0, "us": 0.001}


@dataclass(frozen=True)
class InkConfig:
    """How a pen recording becomes a plan (units explicit)."""

    px_per_mm: float = field(default=1.0 / 0.3, metadata={"range": (1e-3, 1e4)})
    margin_mm: float = field(default=5.0, metadata={"range": (0.0, 1000.0)})
    mm_per_pressure_unit: float = field(default=1.0, metadata={"range": (0.0, 100.0)})
    # raw pressure value that is one pressure unit; 0 = the F channel's declared max (InkML), 1 (CSV)
    pressure_unit: float = field(default=0.0, metadata={"range": (0.0, 1e9)})
    z_touch_mm: float = field(default=0.0, metadata={"range": (-150.0, 150.0)})
    max_depth_mm: float = field(default=5.0, metadata={"range": (0.0, 150.0)})
    resample_ms: float = field(default=5.0, metadata={"range": (0.0, 1e4)})  # 0 keeps the samples
    default_period_ms: float = field(default=5.0, metadata={"range": (1e-3, 1e4)})  # when no T channel
    default_units: Literal["mm", "cm", "m", "in", "himetric"] = "mm"
    flip_y: bool = False  # set when the recording's y axis points up
    pen_up_pressure: float = field(default=0.0, metadata={"range": (-1.0, 1e9)})  # ≤ this: pen up; -1 keeps all
    min_points: int = field(default=2, metadata={"range": (1, 100000)})


@dataclass
class InkTrace:
    """One pen-down trace in physical units: mm, ms, pressure units, degrees."""

    name: str
    xy_mm: np.ndarray  # (N, 2)
    t_ms: np.ndarray  # (N,)
    pressure: np.ndarray | None = None  # (N,) in pressure units
    pitch_deg: np.ndarray | None = None
    rotation_deg: np.ndarray | None = None


# --- InkML ----------------------------------------------------------------------------------
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _xml_id(el: ET.Element) -> str | None:
    for k, v in el.attrib.items():
        if _local(k) == "id":
            return v
    return None


@dataclass
class _Channel:
    name: str
    units: str = ""
    max: float | None = None
    intermittent: bool = False
    resolution: float | None = None  # device units per `res_units`
    res_units: str = ""


def _channels(tf: ET.Element) -> list[_Channel]:
    out: list[_Channel] = []
    for el in tf.iter():
        if _local(el.tag) != "channel":
            continue
        mx = el.get("max")
        out.append(_Channel(name=el.get("name", ""), units=el.get("units", ""),
                            max=float(mx) if mx not in (None, "") else None))
    inter = [c for e in tf if _local(e.tag) == "intermittentChannels" for c in e.iter()
             if _local(c.tag) == "channel"]
    names = {c.get("name") for c in inter}
    for c in out:
        c.intermittent = c.name in names
    return out


_TOKEN = re.compile(r"""\s*([!'"]?)\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\*|\?|[A-Za-z]+)""")


def _parse_trace_text(text: str, n_ch: int, name: str, ch_names: list[str]) -> np.ndarray:
    """Decode a trace's point list into an (N, n_ch) array (NaN where a value is unknown)."""
    rows: list[list[float]] = []
    mode = ["!"] * n_ch
    prev = np.zeros(n_ch)
    vel = np.zeros(n_ch)
    for k, chunk in enumerate(text.split(",")):
        if not chunk.strip():
            continue
        toks = _TOKEN.findall(chunk)
        rest = _TOKEN.sub("", chunk).strip()
        if rest:
            raise InputError(f"trace {name}: point {k}: cannot read {rest!r}")
        vals: list[float] = []
        for i, (prefix, tok) in enumerate(toks):
            if i >= n_ch:
                raise InputError(f"trace {name}: point {k} has {len(toks)} values, the trace format "
                                 f"declares {n_ch} channels {ch_names}")
            if tok in ("T", "F"):  # boolean channel values
                v = 1.0 if tok == "T" else 0.0
            elif tok == "*":
                v = prev[i] + vel[i] if mode[i] != "!" else prev[i]
                vals.append(v)
                continue
            elif tok == "?":
                vals.append(np.nan)
                continue
            else:
                try:
                    v = float(tok)
                except ValueError:
                    raise InputError(f"trace {name}: point {k}, channel {ch_names[i]}: "
                                     f"not a number: {tok!r}") from None
            if prefix:
                mode[i] = prefix
            if mode[i] == "'" and rows:
                vel[i] = v
                v = prev[i] + v
            elif mode[i] == '"' and rows:
                vel[i] = vel[i] + v
                v = prev[i] + vel[i]
            vals.append(v)
        if len(vals) < n_ch:
            raise InputError(f"trace {name}: point {k} has {len(vals)} values, expected {n_ch} "
                             f"(channels {ch_names})")
        arr = np.array(vals, float)
        if rows:
            vel = np.where(np.array([m == "!" for m in mode]), arr - prev, vel)
        prev = arr
        rows.append(vals)
    if not rows:
        raise InputError(f"trace {name}: no points")
    return np.array(rows, float)


def _unit_scale(ch: _Channel, cfg: InkConfig, name: str) -> float:
    """mm per value of a position channel."""
    u = ch.units.lower()
    if u in _MM_PER_UNIT:
        return _MM_PER_UNIT[u]
    if u in ("", "dev"):
        if ch.resolution:
            ru = ch.res_units.lower().replace("1/", "")
            if ru not in _MM_PER_UNIT:
                raise InputError(f"trace {name}: channel {ch.name}: resolution units {ch.res_units!r} "
                                 f"not understood; expected 1/mm, 1/cm or 1/in")
            return _MM_PER_UNIT[ru] / ch.resolution
        return _MM_PER_UNIT[cfg.default_units]
    raise InputError(f"trace {name}: channel {ch.name}: units {ch.units!r} not understood; expected "
                     f"one of {sorted(_MM_PER_UNIT)} or dev with a resolution")


def read_inkml(path: str | Path, config: InkConfig | None = None) -> list[InkTrace]:
    """Parse a W3C InkML file into traces in physical units."""
    cfg = config or InkConfig()
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: InkML file not found")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as exc:
        line, col = exc.position
        raise InputError(f"{p}: malformed XML at line {line}, column {col + 1}: {exc}") from None
    if _local(root.tag) != "ink":
        raise InputError(f"{p}: expected an <ink> root element (W3C InkML), got <{_local(root.tag)}>")
    # trace formats and contexts by id
    formats: dict[str, list[_Channel]] = {}
    contexts: dict[str, list[_Channel]] = {}
    default: list[_Channel] | None = None
    for tf in root.iter():
        if _local(tf.tag) == "traceFormat":
            chans = _channels(tf)
            fid = _xml_id(tf)
            if fid:
                formats[fid] = chans
            if default is None or fid == "DefaultTraceFormat":
                default = chans
    for ctx in root.iter():
        if _local(ctx.tag) != "context":
            continue
        chans = None
        ref = ctx.get("traceFormatRef")
        if ref:
            chans = formats.get(ref.lstrip("#"))
            if chans is None:
                raise InputError(f"{p}: context {_xml_id(ctx)!r}: unknown traceFormatRef {ref!r}")
        for tf in ctx.iter():
            if _local(tf.tag) == "traceFormat":
                chans = _channels(tf)
        if chans is None:
            chans = default or [_Channel("X"), _Channel("Y")]
        for cp in ctx.iter():
            if _local(cp.tag) == "channelProperty" and cp.get("name") == "resolution":
                for c in chans:
                    if c.name == cp.get("channel"):
                        c.resolution = float(cp.get("value", "0")) or None
                        c.res_units = cp.get("units", "")
        cid = _xml_id(ctx)
        if cid:
            contexts[cid] = chans
    traces: list[InkTrace] = []

    def walk(el: ET.Element, ctx_chans: list[_Channel] | None) -> None:
        ref = el.get("contextRef")
        if ref:
            ctx_chans = contexts.get(ref.lstrip("#"))
            if ctx_chans is None:
                raise InputError(f"{p}: <{_local(el.tag)}> {_xml_id(el) or ''}: unknown contextRef {ref!r}")
        tref = el.get("traceFormatRef")
        if tref:
            ctx_chans = formats.get(tref.lstrip("#"))
            if ctx_chans is None:
                raise InputError(f"{p}: unknown traceFormatRef {tref!r}")
        if _local(el.tag) == "trace":
            name = _xml_id(el) or f"#{len(traces)}"
            chans = ctx_chans or default or [_Channel("X"), _Channel("Y")]
            traces.append(_trace_from_values(el.text or "", chans, name, cfg, el.get("timeOffset"), p))
            return
        for child in el:
            if _local(child.tag) not in ("definitions", "context"):
                walk(child, ctx_chans)

    walk(root, None)
    if not traces:
        raise InputError(f"{p}: no <trace> elements")
    return traces


def _trace_from_values(text: str, chans: list[_Channel], name: str, cfg: InkConfig,
                       time_offset: str | None, path: Path) -> InkTrace:
    names = [c.name for c in chans]
    where = f"{path}: trace {name}"
    for req in ("X", "Y"):
        if req not in names:
            raise InputError(f"{where}: missing channel {req}; the trace format has {names}")
    vals = _parse_trace_text(text, len(chans), f"{name} in {path}", names)
    by = {c.name: (c, vals[:, i]) for i, c in enumerate(chans)}

    def finite(ch: str) -> np.ndarray:
        c, v = by[ch]
        bad = ~np.isfinite(v)
        if bad.any() and not c.intermittent:
            raise InputError(f"{where}: channel {ch} has a missing or NaN value at point {int(np.argmax(bad))}")
        return v

    xy = np.stack([finite("X") * _unit_scale(by["X"][0], cfg, name),
                   finite("Y") * _unit_scale(by["Y"][0], cfg, name)], axis=1)
    n = len(xy)
    if "T" in by:
        c, t = by["T"]
        t = finite("T") * _TIME_UNITS.get(c.units.lower() or "ms", np.nan)
        if not np.isfinite(t).all():
            raise InputError(f"{where}: channel T: units {c.units!r} not understood; expected ms, s or us")
    else:
        t = np.arange(n) * cfg.default_period_ms
    if time_offset:
        try:
            t = t + float(time_offset)
        except ValueError:
            raise InputError(f"{where}: timeOffset {time_offset!r} is not a number") from None
    pressure = None
    if "F" in by:
        c, f = by["F"]
        f = finite("F")
        unit = cfg.pressure_unit or (c.max if c.max else 1.0)
        pressure = f / unit
    pitch = rot = None
    angle = {k: by[k] for k in ("OTx", "OTy", "OA", "OE") if k in by}
    if angle:
        def deg(k: str) -> np.ndarray:
            c, v = angle[k]
            s = _ANGLE_UNITS.get(c.units.lower() or "deg")
            if s is None:
                raise InputError(f"{where}: channel {k}: units {c.units!r} not understood; expected deg or rad")
            return finite(k) * s
        if "OTx" in angle and "OTy" in angle:
            tx, ty = np.deg2rad(deg("OTx")), np.deg2rad(deg("OTy"))
            pitch = np.rad2deg(np.arctan(np.hypot(np.tan(tx), np.tan(ty))))
            rot = np.rad2deg(np.arctan2(np.tan(ty), np.tan(tx)))
        elif "OE" in angle:
            pitch = 90.0 - deg("OE")
            rot = deg("OA") if "OA" in angle else None
    return InkTrace(name, xy, t, pressure, pitch, rot)


# --- CSV ------------------------------------------------------------------------------------
_CSV_ALIASES: dict[str, tuple[str, ...]] = {
    "stroke": ("stroke", "trace", "stroke_id", "id"),
    "t": ("t", "t_ms", "time", "time_ms", "timestamp"),
    "x": ("x", "x_mm"), "y": ("y", "y_mm"),
    "p": ("p", "f", "pressure"),
    "tx": ("tilt_x", "tiltx", "otx"), "ty": ("tilt_y", "tilty", "oty"),
    "az": ("azimuth", "oa"), "el": ("elevation", "altitude", "oe"),
}


def read_csv(path: str | Path, config: InkConfig | None = None) -> list[InkTrace]:
    """A CSV pen recording: header row with ``x, y`` (mm, or ``default_units``) and optionally
    ``t`` (ms), ``pressure`` (pressure units × ``pressure_unit``), ``stroke`` (id; without it
    strokes are split where pressure ≤ ``pen_up_pressure``), ``tilt_x, tilt_y`` or
    ``azimuth, elevation`` (deg)."""
    cfg = config or InkConfig()
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: CSV file not found")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{p}: not a UTF-8 text file") from None
    rows = list(csv.reader(line for line in text.splitlines() if line.strip() and not line.startswith("#")))
    if len(rows) < 2:
        raise InputError(f"{p}: expected a header row and at least one data row")
    header = [h.strip().lower() for h in rows[0]]
    col: dict[str, int] = {}
    for key, names in _CSV_ALIASES.items():
        for nm in names:
            if nm in header:
                col[key] = header.index(nm)
                break
    for req in ("x", "y"):
        if req not in col:
            raise InputError(f"{p}: missing column {req!r}; header is {rows[0]}")
    data = np.full((len(rows) - 1, len(header)), np.nan)
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InputError(f"{p}: line {r}: {len(row)} fields, header has {len(header)}")
        for c, v in enumerate(row):
            v = v.strip()
            if v == "":
                continue
            try:
                data[r - 2, c] = float(v)
            except ValueError:
                if c in (col.get("x"), col.get("y"), col.get("t"), col.get("p")):
                    raise InputError(f"{p}: line {r}, column {header[c]!r}: not a number: {v!r}") from None
    for key in ("x", "y", "t", "p", "tx", "ty", "az", "el"):
        if key in col:
            bad = ~np.isfinite(data[:, col[key]])
            if bad.any():
                raise InputError(f"{p}: line {int(np.argmax(bad)) + 2}, column {header[col[key]]!r}: "
                                 f"missing or NaN value")
    unit = cfg.pressure_unit or 1.0
    scale = 1.0 if header[col["x"]].endswith("_mm") else _MM_PER_UNIT[cfg.default_units]
    if "stroke" in col:
        ids = data[:, col["stroke"]]
        starts = np.concatenate([[0], np.nonzero(np.diff(ids) != 0)[0] + 1, [len(ids)]])
        segs = [(f"stroke {ids[a]:g}", a, b) for a, b in zip(starts[:-1], starts[1:])]
    else:
        segs = [("stroke 0", 0, len(data))]
    traces: list[InkTrace] = []
    for name, a, b in segs:
        d = data[a:b]
        t = d[:, col["t"]] if "t" in col else np.arange(len(d)) * cfg.default_period_ms + a * cfg.default_period_ms
        pitch = rot = None
        if "tx" in col and "ty" in col:
            tx, ty = np.deg2rad(d[:, col["tx"]]), np.deg2rad(d[:, col["ty"]])
            pitch = np.rad2deg(np.arctan(np.hypot(np.tan(tx), np.tan(ty))))
            rot = np.rad2deg(np.arctan2(np.tan(ty), np.tan(tx)))
        elif "el" in col:
            pitch = 90.0 - d[:, col["el"]]
            rot = d[:, col["az"]] if "az" in col else None
        traces.append(InkTrace(f"{name} of {p}", np.stack([d[:, col["x"]], d[:, col["y"]]], 1) * scale, t,
                               d[:, col["p"]] / unit if "p" in col else None, pitch, rot))
    return traces


# --- traces → plan ----------------------------------------------------------------------------
def _split_pen_up(tr: InkTrace, cfg: InkConfig) -> list[InkTrace]:
    """Cut a trace where the pen is lifted (pressure ≤ ``pen_up_pressure``); drop the lifted runs."""
    if tr.pressure is None or cfg.pen_up_pressure < 0:
        return [tr]
    down = tr.pressure > cfg.pen_up_pressure
    if down.all():
        return [tr]
    out = []
    idx = np.nonzero(down)[0]
    if idx.size == 0:
        return []
    breaks = np.nonzero(np.diff(idx) > 1)[0]
    for k, seg in enumerate(np.split(idx, breaks + 1)):
        sl = slice(seg[0], seg[-1] + 1)
        out.append(InkTrace(f"{tr.name}.{k}" if len(breaks) else tr.name, tr.xy_mm[sl], tr.t_ms[sl],
                            tr.pressure[sl],
                            None if tr.pitch_deg is None else tr.pitch_deg[sl],
                            None if tr.rotation_deg is None else tr.rotation_deg[sl]))
    return out


def _resample_time(tr: InkTrace, dt: float) -> InkTrace:
    if dt <= 0 or len(tr.t_ms) < 2:
        return tr
    t = np.arange(tr.t_ms[0], tr.t_ms[-1] + 1e-9, dt)
    if t[-1] < tr.t_ms[-1] - 1e-9:
        t = np.append(t, tr.t_ms[-1])

    def f(v: np.ndarray | None) -> np.ndarray | None:
        return None if v is None else np.interp(t, tr.t_ms, v)

    xy = np.stack([np.interp(t, tr.t_ms, tr.xy_mm[:, 0]), np.interp(t, tr.t_ms, tr.xy_mm[:, 1])], 1)
    rot = None
    if tr.rotation_deg is not None:  # interpolate angles on the circle
        r = np.unwrap(np.deg2rad(tr.rotation_deg))
        rot = np.rad2deg(np.interp(t, tr.t_ms, r))
    return InkTrace(tr.name, xy, t, f(tr.pressure), f(tr.pitch_deg), rot)


def traces_to_plan(traces: list[InkTrace], config: InkConfig | None = None, source: str = "") -> DrawingPlan:
    """Build the plan: checks time, resamples, maps pressure to z and places it on the sheet."""
    cfg = config or InkConfig()
    kept: list[InkTrace] = []
    for tr in traces:
        if len(tr.t_ms) > 1:
            dt = np.diff(tr.t_ms)
            if (dt <= 0).any():
                k = int(np.argmax(dt <= 0)) + 1
                raise InputError(f"trace {tr.name}: time T is not increasing at point {k} "
                                 f"({tr.t_ms[k - 1]:g} → {tr.t_ms[k]:g} ms)")
        for field_name, v in (("X/Y", tr.xy_mm), ("F", tr.pressure), ("tilt", tr.pitch_deg)):
            if v is not None and not np.isfinite(v).all():
                raise InputError(f"trace {tr.name}: channel {field_name} has NaN or infinite values")
        for part in _split_pen_up(tr, cfg):
            if len(part.t_ms) >= cfg.min_points:
                kept.append(_resample_time(part, cfg.resample_ms))
    if not kept:
        raise InputError(f"{source or 'recording'}: no pen-down trace with at least {cfg.min_points} points")
    allxy = np.vstack([t.xy_mm for t in kept])
    if cfg.flip_y:
        ymax = allxy[:, 1].max()
        for t in kept:
            t.xy_mm = np.stack([t.xy_mm[:, 0], ymax - t.xy_mm[:, 1]], 1)
        allxy = np.vstack([t.xy_mm for t in kept])
    lo, hi = allxy.min(axis=0), allxy.max(axis=0)
    origin = lo - cfg.margin_mm
    size_mm = hi - lo + 2 * cfg.margin_mm
    shape = (max(1, int(np.ceil(size_mm[1] * cfg.px_per_mm))), max(1, int(np.ceil(size_mm[0] * cfg.px_per_mm))))
    strokes: list[Stroke] = []
    nodes: list[Junction] = []
    t_meta: list[dict[str, Any]] = []
    for i, tr in enumerate(kept):
        pts = (tr.xy_mm - origin) * cfg.px_per_mm
        if tr.pressure is not None:
            z = cfg.z_touch_mm - np.clip(tr.pressure * cfg.mm_per_pressure_unit, 0.0, cfg.max_depth_mm)
        else:
            z = np.full(len(pts), cfg.z_touch_mm)
        strokes.append(Stroke(id=i, points=pts, z_mm=z, rotation_deg=tr.rotation_deg, pitch_deg=tr.pitch_deg,
                              start_node=2 * i, end_node=2 * i + 1))
        nodes.append(Junction(2 * i, pts[0], 0.0, "free_end", [(i, "start")]))
        nodes.append(Junction(2 * i + 1, pts[-1], 0.0, "free_end", [(i, "end")]))
        t_meta.append({"trace": tr.name, "t0_ms": round(float(tr.t_ms[0]), 3),
                       "duration_ms": round(float(tr.t_ms[-1] - tr.t_ms[0]), 3)})
    meta = {"input": "pen", "resample_ms": cfg.resample_ms, "origin_mm": np.round(origin, 4).tolist(),
            "mm_per_pressure_unit": cfg.mm_per_pressure_unit, "traces": t_meta}
    return DrawingPlan(image_shape=shape, px_per_mm=cfg.px_per_mm, strokes=strokes, junctions=nodes,
                       source=source, meta=meta)


def plan_from_file(path: str | Path, config: InkConfig | None = None) -> DrawingPlan:
    """Read a ``.inkml`` (W3C InkML) or ``.csv`` pen recording into an executable plan."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in (".inkml", ".xml"):
        traces = read_inkml(p, config)
    elif suffix == ".csv":
        traces = read_csv(p, config)
    else:
        raise InputError(f"{p}: expected a .inkml or .csv pen recording, got {suffix or 'no extension'!r}")
    try:
        return traces_to_plan(traces, config, source=str(p))
    except InputError as exc:
        msg = str(exc)
        raise InputError(msg if str(p) in msg else f"{p}: {msg}") from None


def load_ink_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> InkConfig:
    """``InkConfig`` from a YAML file's ``ink`` section (or the defaults)."""
    from robodraw_core.configio import load_config

    return load_config(InkConfig, path, "ink" if path is not None else None, overrides)
