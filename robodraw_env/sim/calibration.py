"""Width and end offset vs z (thesis Fig 4.13–4.14 and the offset of Fig 5.3), for any executor.

Draws one straight test stroke per z, photographs the sheet, rectifies it to the reference
frame, thresholds it and measures each stroke: its width (ink area / length over the middle of
the stroke) and how far its ink stops short of the commanded end. The same code calibrates a
real robot: only the executor changes, and rectification then cannot use ``H_true``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from planners.types import DrawingPlan, Stroke
from robodraw_core.errors import InputError
from robodraw_env.executor import Execution, Executor
from robodraw_env.vision.width import median_width_px

DEFAULT_Z = tuple(round(-0.3 * i, 2) + 0.0 for i in range(0, 9))  # 0 … −2.4 mm (case 1's steps)


@dataclass(frozen=True)
class CalibrationLayout:
    """The test sheet: horizontal strokes, one per z, ``spacing_mm`` apart."""

    z_mm: tuple[float, ...] = DEFAULT_Z
    length_mm: float = 40.0
    spacing_mm: float = 8.0
    border_mm: float = 12.0
    px_per_mm: float = 8.0  # finer than the drawings: the camera resolves ~6 px/mm here


@dataclass
class CalibrationResult:
    z_mm: list[float]
    width_mm: list[float]
    end_offset_mm: list[float]
    width_skeleton_mm: list[float]
    rectification: str
    extras: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        r = lambda v: [round(float(x), 4) for x in v]  # noqa: E731
        return {"z_mm": r(self.z_mm), "width_mm": r(self.width_mm),
                "end_offset_mm": r(self.end_offset_mm),
                "width_skeleton_mm": r(self.width_skeleton_mm),
                "rectification": self.rectification, **self.extras}


def calibration_plan(lay: CalibrationLayout) -> DrawingPlan:
    """Strokes left → right at rows ``border + i·spacing``, z from ``lay.z_mm``; the image
    is twice as wide as the strokes need, keeping the sheet's centre mark off them."""
    if not lay.z_mm:
        raise InputError("calibration: no z values given")
    ppm = lay.px_per_mm
    # the strokes fill the left half so the layout's centre cross (at w/2, h/2) stays clear
    w = int(round(2 * (lay.length_mm + lay.border_mm + 10.0) * ppm))
    h = int(round((2 * lay.border_mm + (len(lay.z_mm) - 1) * lay.spacing_mm) * ppm))
    strokes = []
    for i, z in enumerate(lay.z_mm):
        y = (lay.border_mm + i * lay.spacing_mm) * ppm
        x0, x1 = lay.border_mm * ppm, (lay.border_mm + lay.length_mm) * ppm
        n = int(lay.length_mm * 2) + 1
        pts = np.stack([np.linspace(x0, x1, n), np.full(n, y)], axis=1)
        strokes.append(Stroke(i, pts, z_mm=float(z)))
    return DrawingPlan((h, w), ppm, strokes, source="calibration")


def commanded_reference(plan: DrawingPlan, width_mm: float = 1.0) -> np.ndarray:
    """The test sheet as intended (bool ink, 1 mm lines): the reference to rectify against."""
    ref = np.zeros(plan.image_shape, np.uint8)
    t = max(1, int(round(width_mm * plan.px_per_mm)))
    for s in plan.strokes:
        cv2.polylines(ref, [np.round(s.points).astype(np.int32)], False, 1, t)
    return ref.astype(bool)


def rectify_capture(execution: Execution, plan: DrawingPlan, method: str = "dlt"
                    ) -> tuple[np.ndarray, str]:
    """The captured picture in the reference frame, and which rectification produced it.

    ``method="oracle"`` uses the executor's ``H_true`` (sim only). Otherwise the vision
    pipeline's ``rectify`` is used (default ``dlt``: from the registration marks alone, since
    the strokes' widths are what is being measured and must not steer the alignment); if that
    module is missing we fall back to ``H_true`` when the backend knows it, and say so.
    """
    cap = execution.captured
    grey = cap if cap.ndim == 2 else cv2.cvtColor(cap, cv2.COLOR_RGB2GRAY)
    shape = plan.image_shape
    if method != "oracle":
        try:
            from robodraw_env.vision.rectify import rectify, warp_to_reference
        except ImportError:
            rectify = None
        if rectify is not None:
            rect = rectify(cap, commanded_reference(plan), layout=execution.layout,
                           method=method)
            return np.asarray(warp_to_reference(grey, rect.H, shape)), f"vision:{rect.method}"
    if execution.H_true is None:
        raise InputError("calibration: this backend gives no true homography and the vision "
                         "rectifier (robodraw_env.vision.rectify) is not installed")
    out = cv2.warpPerspective(grey, execution.H_true, (shape[1], shape[0]),
                              flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out, "oracle"


def ink_mask(rectified: np.ndarray, stroke_px: float = 40.0) -> np.ndarray:
    """Ink pixels of a rectified picture: the vision pipeline's binariser when present, else a
    local-background threshold (robust to the lighting gradient). ``stroke_px`` must exceed
    the widest stroke."""
    try:
        from robodraw_env.vision.binarize import ink_mask as vision_ink_mask
    except ImportError:
        vision_ink_mask = None
    if vision_ink_mask is not None:
        return np.asarray(vision_ink_mask(rectified, stroke_px=stroke_px), bool)
    g = rectified.astype(np.float32)
    k = int(stroke_px) | 1
    bg = cv2.dilate(g, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    bg = cv2.GaussianBlur(bg, (0, 0), stroke_px / 4)
    return g < 0.5 * bg


def measure_strokes(mask: np.ndarray, plan: DrawingPlan, lay: CalibrationLayout
                    ) -> tuple[list[float], list[float], list[float], list[float]]:
    """Per test stroke: width (mm, area/length), ink end offset (mm, + = short of the end),
    the skeleton median width (mm, ``vision.width.median_width_px``) and the fraction of the
    stroke's length that has ink (< 1: a broken trace, Fig 5.7)."""
    ppm = plan.px_per_mm
    half_band = int(0.45 * lay.spacing_mm * ppm)
    widths, offsets, skel, cover = [], [], [], []
    for s in plan.strokes:
        y = int(round(s.points[0, 1]))
        x0, x1 = s.points[0, 0], s.points[-1, 0]
        band = mask[max(0, y - half_band): y + half_band + 1]
        cols = band.sum(axis=0).astype(float)
        a, b = int(x0 + 0.3 * (x1 - x0)), int(x0 + 0.7 * (x1 - x0))
        widths.append(float(np.mean(cols[a:b])) / ppm)
        # last inked column up to 3 mm beyond the commanded end (a broken trace still ends
        # where its last piece ends)
        stop = min(len(cols), int(x1 + 3 * ppm))
        inked = np.flatnonzero(cols[int(x0):stop] > 0)
        offsets.append(float(x1 - (int(x0) + inked[-1] + 0.5)) / ppm if len(inked)
                       else float("nan"))
        # coverage past the pen-down ramp (a stroke's ink starts up to a few mm in, by design)
        # and short of the end (the offset effect): the middle 15–80 % is what breaks
        c0, c1 = int(x0 + 0.15 * (x1 - x0)), int(x0 + 0.8 * (x1 - x0))
        cover.append(float(np.mean(cols[c0:c1] > 0)))
        skel.append(median_width_px(band[:, a:b]) / ppm)
    return widths, offsets, skel, cover


def calibrate(executor: Executor, rng: np.random.Generator, lay: CalibrationLayout | None = None,
              method: str = "dlt", reset: bool = True) -> CalibrationResult:
    """Run the calibration sheet on ``executor`` and measure it (see the module docstring)."""
    lay = lay or CalibrationLayout()
    plan = calibration_plan(lay)
    if reset:
        executor.reset(rng)
    ex = executor.execute(plan, rng)
    if ex.aborted:
        raise InputError(f"calibration: the execution was aborted: {ex.reason}")
    rect, used = rectify_capture(ex, plan, method)
    mask = ink_mask(rect, stroke_px=6.0 * plan.px_per_mm)
    w, off, skel, cover = measure_strokes(mask, plan, lay)
    extras: dict[str, Any] = {"coverage": [round(c, 4) for c in cover],
                              "px_per_mm": plan.px_per_mm, "length_mm": lay.length_mm}
    if ex.ink is not None:  # the sim's ground truth, for checking the vision measurement
        tw, toff, _, _ = measure_strokes(ex.ink > 0.5, plan, lay)
        extras["true_width_mm"] = [round(v, 4) for v in tw]
        extras["true_end_offset_mm"] = [round(v, 4) for v in toff]
    if "end_offset_px" in ex.info:
        extras["tip_end_offset_mm"] = [round(v / plan.px_per_mm, 4)
                                       for v in ex.info["end_offset_px"]]
    return CalibrationResult(list(lay.z_mm), w, off, skel, used, extras)


# thesis Fig 4.14, read off the figure: width grows about linearly with depth, ~1.2 mm at
# z = -0.9 mm to ~2.1 mm at -1.8 mm (the case-1 lines are reached there)
THESIS_FIG_4_14 = ((-0.9, 1.2), (-1.8, 2.1))


def footprint_picture(brush: Any, depth_mm: float, px_per_mm: float = 20.0) -> np.ndarray:
    """The tuft's ink footprint (a bool picture) mid-way along a straight stroke at a depth,
    moving right: the union of the touching contact points' discs."""
    from robodraw_env.sim.brush import BrushParams
    from robodraw_env.sim.tuft import contact_points, simulate_tuft

    p = BrushParams.from_config(brush)
    hold = np.stack([np.arange(0, 30, 0.3), np.zeros(100)], axis=1)
    r = simulate_tuft([hold], [np.full(100, depth_mm)], p, 0.3 / p.feed_mm_s, 1)
    xy, rad = contact_points(p, r.nodes[0], np.full(len(r.nodes[0]), depth_mm), 24)
    t = 60
    size = int(12 * px_per_mm)
    img = np.zeros((size, size), np.uint8)
    c = np.array([size * 0.75, size / 2])  # the ferrule, drawn near the right
    for (x, y), rr in zip(xy[t] - hold[t], rad[t]):
        if rr > 0:
            cv2.circle(img, (int(round(c[0] + x * px_per_mm)), int(round(c[1] + y * px_per_mm))),
                       max(1, int(round(rr * px_per_mm))), 1, -1)
    cv2.drawMarker(img, (int(c[0]), int(c[1])), 2, cv2.MARKER_CROSS, 10, 1)
    return img


def plot_calibration(result: CalibrationResult, path: str, brush: Any = None,
                     footprint_z: tuple[float, ...] = (-0.3, -0.9, -1.8)) -> None:
    """Fig 4.14 (width vs z) and the Fig 5.3 offset (end offset vs z), side by side; with a
    tuft ``brush`` (``BrushConfig``), its footprints at three depths below them."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if brush is None:
        fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
        feet = []
    else:
        fig = plt.figure(figsize=(9, 6.4))
        gs = fig.add_gridspec(2, 6, height_ratios=[1.0, 0.8])
        a, b = fig.add_subplot(gs[0, :3]), fig.add_subplot(gs[0, 3:])
        feet = [fig.add_subplot(gs[1, 2 * i:2 * i + 2]) for i in range(len(footprint_z))]
    a.plot(result.z_mm, result.width_mm, "o-", label="measured (area/length)")
    a.plot(result.z_mm, result.width_skeleton_mm, "s--", alpha=0.6, label="skeleton median")
    tz, tw = zip(*THESIS_FIG_4_14)
    a.plot(tz, tw, "k:", marker="^", label="thesis Fig 4.14 (read off)")
    a.set_xlabel("z (mm)")
    a.set_ylabel("stroke width (mm)")
    a.invert_xaxis()
    a.legend(fontsize=8)
    a.set_title("width vs z (Fig 4.14)")
    b.plot(result.z_mm, result.end_offset_mm, "o-", color="C3")
    b.set_xlabel("z (mm)")
    b.set_ylabel("ink stops short of end (mm)")
    b.invert_xaxis()
    b.set_title("end offset vs z (Fig 5.3)")
    touch = float(getattr(brush, "touch_mm", 0.05)) if brush is not None else 0.05
    for ax, z in zip(feet, footprint_z):
        ax.imshow(footprint_picture(brush, touch - z), cmap="Greys", vmin=0, vmax=2)
        ax.set_title(f"footprint, z = {z} mm (moving →; + ferrule)", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

