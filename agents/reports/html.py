"""Pieces shared by the HTML reports: escaping, images as data URIs or links, SVG line charts.

Everything is plain HTML + inline SVG + a little vanilla JS, so a report opens offline from
disk in any browser, with nothing fetched from a network.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robodraw_core.errors import InputError

PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf")


def esc(x: object) -> str:
    return html.escape(str(x), quote=True)


def fmt(x: object, digits: int = 3) -> str:
    """A number for a table cell: fixed digits for floats, '—' for missing."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return "—" if not np.isfinite(x) else f"{float(x):.{digits}f}"
    return esc(x)


class Images:
    """How a report refers to an image file: embedded (data URI) or linked (relative path).

    Embedded reports are one file that can be mailed around; linked ones stay small and must
    sit where their images are (e.g. inside the run directory).
    """

    def __init__(self, out_path: Path, embed: bool = True, jpeg_over_bytes: int = 120_000) -> None:
        self.out_dir = out_path.resolve().parent
        self.embed = embed
        self.jpeg_over_bytes = jpeg_over_bytes

    def src(self, path: Path, photo: bool = False) -> str:
        """``src`` for ``path``; a large photographic PNG is embedded as JPEG to keep pages small."""
        path = Path(path)
        if not path.is_file():
            raise InputError(f"{path}: image referenced by the report does not exist")
        if not self.embed:
            return esc(Path(os.path.relpath(path.resolve(), self.out_dir)).as_posix())
        data = path.read_bytes()
        mime = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
                ".svg": "image/svg+xml"}.get(path.suffix.lower(), "application/octet-stream")
        if photo and mime == "image/png" and len(data) > self.jpeg_over_bytes:
            import cv2

            img = cv2.imread(str(path), cv2.IMREAD_COLOR)
            ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85]) if img is not None \
                else (False, None)
            if ok:
                data, mime = buf.tobytes(), "image/jpeg"
        return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


@dataclass
class Series:
    name: str
    x: Sequence[float]
    y: Sequence[float | None]
    colour: str = PALETTE[0]
    dash: str = ""
    band: tuple[Sequence[float], Sequence[float]] | None = None  # (lo, hi) per x, e.g. a CI
    step: bool = False


@dataclass
class Chart:
    title: str
    series: list[Series]
    x_label: str = "execution"
    y_label: str = ""
    y_range: tuple[float, float] | None = None
    hlines: list[tuple[float, str]] = field(default_factory=list)  # (y, label), e.g. thresholds
    x_marks: Sequence[int] = ()  # x values that get a hidden marker the page's JS can switch on
    width: int = 282
    height: int = 210


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    span = hi - lo
    if span <= 0:
        return [lo]
    raw = span / max(n - 1, 1)
    mag = 10 ** np.floor(np.log10(raw))
    step = min((s * mag for s in (1, 2, 2.5, 5, 10) if s * mag >= raw), default=raw)
    start = np.ceil(lo / step - 1e-9) * step
    return [round(float(v), 10) + 0.0 for v in np.arange(start, hi + step * 1e-6, step)]  # no "-0"


_ML, _MR, _MT, _MB = 42, 10, 22, 34  # plot margins: left, right, top, bottom


@dataclass(frozen=True)
class _Frame:
    """The plot area and the data ranges it shows: data → SVG coordinates."""

    x0: float
    x1: float
    y0: float
    y1: float
    pw: float
    ph: float

    def px(self, x: float) -> float:
        return _ML + (x - self.x0) / (self.x1 - self.x0) * self.pw

    def py(self, y: float) -> float:
        return _MT + (1 - (min(max(y, self.y0), self.y1) - self.y0) / (self.y1 - self.y0)) * self.ph


def _legend_layout(c: Chart) -> tuple[list[tuple[float, int, Series]], int]:
    """Legend entries (x, row, series) under the plot, in rows, so it never hides a line; and
    the extra height the rows take."""
    legend: list[tuple[float, int, Series]] = []
    lx, row = float(_ML), 0
    for s in c.series:
        wid = 22 + 5.6 * len(s.name) + 10
        if lx + wid > c.width - _MR and lx > _ML:
            lx, row = float(_ML), row + 1
        legend.append((lx, row, s))
        lx += wid
    return legend, (13 * (row + 1) if c.series else 0)


def _frame(c: Chart) -> _Frame:
    """Data ranges covering every series, band and threshold line (or ``c.y_range``)."""
    xs = [float(x) for s in c.series for x in s.x]
    ys = [float(y) for s in c.series for y in s.y if y is not None and np.isfinite(y)]
    for s in c.series:
        if s.band:
            ys += [float(v) for v in (*s.band[0], *s.band[1]) if v is not None and np.isfinite(v)]
    ys += [y for y, _ in c.hlines]
    x0, x1 = (min(xs), max(xs)) if xs else (0.0, 1.0)
    if x1 <= x0:
        x0, x1 = x0 - 0.5, x1 + 0.5
    if c.y_range:
        y0, y1 = c.y_range
    else:
        y0, y1 = (min(ys), max(ys)) if ys else (0.0, 1.0)
        pad = 0.08 * (y1 - y0) if y1 > y0 else 0.5
        y0, y1 = y0 - pad, y1 + pad
    return _Frame(x0, x1, y0, y1, c.width - _ML - _MR, c.height - _MT - _MB)


def _axes_svg(c: Chart, f: _Frame) -> list[str]:
    """Grid, ticks, axis labels, threshold lines and the hidden per-execution markers."""
    px, py, pw, ph = f.px, f.py, f.pw, f.ph
    out = []
    for t in _ticks(f.y0, f.y1):
        out.append(f'<line x1="{_ML}" x2="{_ML + pw}" y1="{py(t):.1f}" y2="{py(t):.1f}" class="gl"/>'
                   f'<text x="{_ML - 4}" y="{py(t) + 3:.1f}" class="tk" text-anchor="end">{t:g}</text>')
    xs = [float(x) for s in c.series for x in s.x]
    xt = sorted(set(int(round(x)) for x in xs)) if xs and f.x1 - f.x0 <= 24 else _ticks(f.x0, f.x1, 6)
    for t in xt:
        out.append(f'<text x="{px(t):.1f}" y="{_MT + ph + 13}" class="tk" text-anchor="middle">{t:g}</text>')
    out.append(f'<text x="{_ML + pw / 2}" y="{c.height - 4}" class="tk" text-anchor="middle">'
               f'{esc(c.x_label)}</text>')
    if c.y_label:
        out.append(f'<text transform="translate(10,{_MT + ph / 2}) rotate(-90)" class="tk" '
                   f'text-anchor="middle">{esc(c.y_label)}</text>')
    for y, label in c.hlines:
        out.append(f'<line x1="{_ML}" x2="{_ML + pw}" y1="{py(y):.1f}" y2="{py(y):.1f}" class="hl"/>'
                   f'<text x="{_ML + pw - 2}" y="{py(y) - 3:.1f}" class="tk" text-anchor="end">'
                   f'{esc(label)}</text>')
    for m in c.x_marks:
        out.append(f'<line class="xmark" data-i="{int(m)}" x1="{px(m):.1f}" x2="{px(m):.1f}" '
                   f'y1="{_MT}" y2="{_MT + ph}"/>')
    return out


def _series_svg(s: Series, f: _Frame) -> list[str]:
    """One series: its CI band, its (step) line, and a point with a hover title per value."""
    px, py = f.px, f.py
    out = []
    pts = [(float(x), float(y)) for x, y in zip(s.x, s.y) if y is not None and np.isfinite(y)]
    if s.band:
        lo = [(float(x), float(v)) for x, v in zip(s.x, s.band[0]) if v is not None]
        hi = [(float(x), float(v)) for x, v in zip(s.x, s.band[1]) if v is not None]
        if lo and hi:
            poly = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in lo + hi[::-1])
            out.append(f'<polygon points="{poly}" fill="{s.colour}" opacity="0.15"/>')
    if len(pts) > 1:
        if s.step:
            d = [f"{px(pts[0][0]):.1f},{py(pts[0][1]):.1f}"]
            for (_xa, ya), (xb, yb) in zip(pts, pts[1:]):
                d += [f"{px(xb):.1f},{py(ya):.1f}", f"{px(xb):.1f},{py(yb):.1f}"]
            line = " ".join(d)
        else:
            line = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in pts)
        dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
        out.append(f'<polyline points="{line}" fill="none" stroke="{s.colour}" '
                   f'stroke-width="1.6"{dash}/>')
    for x, y in pts:
        out.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="2.6" fill="{s.colour}">'
                   f'<title>{esc(s.name)} at {x:g}: {y:.4g}</title></circle>')
    return out


def svg_chart(c: Chart) -> str:
    """A small line chart as inline SVG; points carry hover titles."""
    legend, extra = _legend_layout(c)
    w, h = c.width, c.height + extra
    f = _frame(c)
    out = [f'<svg class="chart" xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" '
           f'width="{w}" height="{h}" role="img" aria-label="{esc(c.title)}">',
           f'<text x="{_ML}" y="14" class="ct">{esc(c.title)}</text>',
           f'<rect x="{_ML}" y="{_MT}" width="{f.pw}" height="{f.ph}" class="frame"/>']
    out += _axes_svg(c, f)
    for s in c.series:
        out += _series_svg(s, f)
    for lx, row, s in legend:
        ly = c.height + 9 + 13 * row
        dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
        out.append(f'<line x1="{lx}" x2="{lx + 14}" y1="{ly - 3}" y2="{ly - 3}" stroke="{s.colour}" '
                   f'stroke-width="2"{dash}/><text x="{lx + 18}" y="{ly}" class="tk">{esc(s.name)}</text>')
    out.append("</svg>")
    return "".join(out)


CSS = """
:root{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;font-size:14px;color:#222}
body{margin:0 auto;max-width:1280px;padding:12px 18px 40px}
h1{font-size:1.45em;margin:.3em 0}h2{font-size:1.15em;margin:1.2em 0 .4em;border-bottom:1px solid #ddd}
h3{font-size:1.02em;margin:.4em 0}
.sub{color:#666}.ok{color:#11772b;font-weight:600}.bad{color:#b3141b;font-weight:600}
.warn{background:#fff4d6;border:1px solid #e8c468;padding:6px 10px;border-radius:4px}
table{border-collapse:collapse;margin:4px 0 10px}th,td{padding:2px 8px;border-bottom:1px solid #eee;
text-align:right;font-variant-numeric:tabular-nums}th{background:#f6f6f6;text-align:center}
td.l,th.l{text-align:left}
figure{margin:0;display:inline-block;vertical-align:top}figcaption{font-size:.85em;color:#555}
.imgs{display:flex;gap:10px;flex-wrap:wrap}.imgs figure{width:32%;min-width:240px}
.imgs img,.pimg img{width:100%;display:block;border:1px solid #ccc;image-rendering:auto}
.ov{position:relative}.ov svg.nodes{position:absolute;inset:0;width:100%;height:100%}
.ov circle.node{fill:transparent}.ov circle.node:hover,.ov circle.node.hl{fill:rgba(255,230,0,.45)}
.ov text{font-weight:bold;font-family:sans-serif;paint-order:stroke;stroke:#fff;pointer-events:none}
.nolabels .ov text{display:none}
.cols{display:flex;gap:18px;flex-wrap:wrap;align-items:flex-start}
.charts{display:flex;flex-wrap:wrap;gap:6px}
svg.chart .ct{font:600 12px sans-serif}svg.chart .tk{font:10px sans-serif;fill:#444}
svg.chart .frame{fill:none;stroke:#bbb}svg.chart .gl{stroke:#eee}
svg.chart .hl{stroke:#999;stroke-dasharray:3,3}
svg.chart .xmark{stroke:#f0a000;stroke-width:6;opacity:.35;display:none}svg.chart .xmark.on{display:inline}
.controls{position:sticky;top:0;background:#fff;z-index:5;padding:6px 0;border-bottom:1px solid #ddd;
display:none;align-items:center;gap:10px}
.js .controls{display:flex}.controls input[type=range]{flex:1;max-width:520px}
.controls button{font-size:1em;padding:2px 10px}
section.execution{border-top:2px solid #ddd;padding-top:6px;margin-top:10px}
tr.open td{background:#fde8e8}tr.hl td{background:#fff3b0}
pre{background:#f6f6f6;padding:8px;overflow:auto;max-height:420px;font-size:12px}
code.cmd{display:block;background:#f1f4f8;padding:6px 8px;white-space:pre-wrap;word-break:break-all}
.grid{display:grid;gap:8px;justify-content:start}.cell{font-size:.85em}.cell img{width:100%;border:3px solid #ccc}
.cell.fail img{border-color:#d62728}.cell.pass img{border-color:#2ca02c}
.missing{display:flex;align-items:center;justify-content:center;aspect-ratio:1;background:#f3f3f3;
color:#888;border:1px dashed #bbb}
"""


def page(title: str, body: str, script: str = "", refresh_s: float | None = None) -> str:
    """The whole document: one file, inline CSS and JS, no network references.

    ``refresh_s``: the browser reloads the page that often (a run still being drawn).
    """
    js = f"<script>\n{script}\n</script>" if script else ""
    refresh = f'<meta http-equiv="refresh" content="{max(1, round(refresh_s))}">' if refresh_s else ""
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">{refresh}'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{esc(title)}</title><style>{CSS}</style></head>\n"
            f"<body>\n{body}\n{js}\n</body></html>\n")
