"""SVG preview of a drawing plan (like thesis Fig 3.20): what a person checks before drawing.

Strokes coloured by execution order (blue → red) and numbered at their start, a circle at
each start and a cross at each end, junction circles (MIC radius), pen-up moves dashed,
all over the faint original.
"""

from __future__ import annotations

import base64
import colorsys
import io
from xml.sax.saxutils import escape

import numpy as np

from planners.types import Drawing, DrawingPlan


def _colour(k: int, n: int) -> str:
    hue = 0.66 * (1.0 - (k / max(1, n - 1)))  # blue (first) → red (last)
    r, g, b = colorsys.hsv_to_rgb(hue, 0.9, 0.8)
    return f"#{int(r * 255):02x}{int(g * 255):02x}{int(b * 255):02x}"


def _png_data_uri(drawing: Drawing) -> str:
    from PIL import Image

    img = drawing.gray if drawing.gray is not None and drawing.gray.shape == drawing.ink.shape \
        else np.where(drawing.ink, 0, 255).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(np.asarray(img, dtype=np.uint8)).save(buf, format="PNG", optimize=True)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _path(points: np.ndarray) -> str:
    if len(points) == 1:
        x, y = points[0]
        return f"M{x:.1f},{y:.1f}l0.01,0"
    head = f"M{points[0, 0]:.1f},{points[0, 1]:.1f}"
    return head + "L" + " ".join(f"{x:.1f},{y:.1f}" for x, y in points[1:])


def plan_to_svg(plan: DrawingPlan, drawing: Drawing | None = None, *,
                show_numbers: bool = True, show_junctions: bool = True) -> str:
    """An SVG document (string) previewing ``plan`` at the target image's pixel size."""
    h, w = plan.image_shape
    n = len(plan.strokes)
    base = max(1.0, min(w, h) / 580.0)
    sw = max(1.2, 0.35 * float(np.median([s.width_px for s in plan.strokes] or [3.0])))
    font = 9.0 * base
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
        f'width="{w}" height="{h}" viewBox="0 0 {w} {h}">',
        f"<title>{escape(plan.source or 'drawing plan')}: {n} strokes, "
        f"pen-up {plan.pen_up_px():.0f} px</title>",
        f'<rect width="{w}" height="{h}" fill="white"/>',
    ]
    if drawing is not None:
        out.append(f'<image x="0" y="0" width="{w}" height="{h}" opacity="0.22" '
                   f'preserveAspectRatio="none" xlink:href="{_png_data_uri(drawing)}"/>')
    if show_junctions:
        out.append('<g fill="none" stroke="#7a7a7a" stroke-width="1">')
        for j in plan.junctions:
            if j.kind == "junction":
                out.append(f'<circle cx="{j.xy[0]:.1f}" cy="{j.xy[1]:.1f}" r="{j.radius:.1f}"/>')
        out.append("</g>")
    # pen-up moves
    out.append(f'<g fill="none" stroke="#444" stroke-width="{0.8 * base:.2f}" '
               f'stroke-dasharray="{4 * base:.1f},{3 * base:.1f}" opacity="0.7">')
    for a, b in zip(plan.strokes[:-1], plan.strokes[1:]):
        out.append(f'<line x1="{a.end[0]:.1f}" y1="{a.end[1]:.1f}" '
                   f'x2="{b.start[0]:.1f}" y2="{b.start[1]:.1f}"/>')
    out.append("</g>")
    trajs = {t.stroke_id: t for t in plan.trajectories()}
    out.append(f'<g fill="none" stroke-width="{sw:.2f}" stroke-linecap="round" '
               'stroke-linejoin="round">')
    for k, s in enumerate(plan.strokes):
        pts = trajs[s.id].points if s.id in trajs else s.points
        out.append(f'<path d="{_path(pts)}" stroke="{_colour(k, n)}"><title>#{k + 1} '
                   f'(stroke {s.id}, {s.length_px:.0f} px)</title></path>')
    out.append("</g>")
    # start circles, end crosses, order numbers
    r0 = 2.6 * base
    out.append(f'<g stroke-width="{0.9 * base:.2f}" font-family="sans-serif" '
               f'font-size="{font:.1f}">')
    for k, s in enumerate(plan.strokes):
        c = _colour(k, n)
        x0, y0 = s.start
        out.append(f'<circle cx="{x0:.1f}" cy="{y0:.1f}" r="{r0:.1f}" fill="white" stroke="{c}"/>')
        if not s.closed and len(s.points) > 1:
            x1, y1 = s.end
            d = r0 * 0.9
            out.append(f'<path d="M{x1 - d:.1f},{y1 - d:.1f}L{x1 + d:.1f},{y1 + d:.1f}'
                       f'M{x1 - d:.1f},{y1 + d:.1f}L{x1 + d:.1f},{y1 - d:.1f}" stroke="{c}"/>')
        if show_numbers:
            t = s.outward_tangent("start") if len(s.points) > 1 else np.array([1.0, 0.0])
            tx, ty = s.start + t * (r0 + font * 0.8) + np.array([-font * 0.3, font * 0.35])
            out.append(f'<text x="{tx:.1f}" y="{ty:.1f}" fill="{c}" stroke="white" '
                       f'stroke-width="{2.2 * base:.1f}" paint-order="stroke">{k + 1}</text>')
    out.append("</g>")
    out.append("</svg>")
    return "\n".join(out) + "\n"
