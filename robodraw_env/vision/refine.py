"""Fast homography refinement: ECC intensity alignment, coarse to fine, on normalised images.

Plain ECC on raw camera images stops pixels away: the lighting gradient and the table around
the sheet are not in the template. We align the camera's *reflectance* (image ÷ local paper
level, see ``binarize``) to a rendering of what the sheet should look like in the reference
frame (the registration marks and/or the target drawing), only inside the sheet, on a pyramid
from coarse to fine. OpenCV raises when ECC diverges; we then keep the best estimate so far.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.marks import render_marks


@dataclass
class EccResult:
    H: np.ndarray  # captured -> reference
    converged: bool
    rho: float  # final correlation coefficient (-1 when no level ran)
    levels_done: int
    message: str = ""


@dataclass
class Template:
    """A reference-frame picture to align to: ``image`` (float32, paper = 1, ink = 0) and ``mask``.

    ``offset`` is where reference px (0, 0) lies in the template: template = reference + offset.
    """

    image: np.ndarray
    mask: np.ndarray
    offset: float


@lru_cache(maxsize=8)
def _render_marks_precisely(layout: SheetLayout, shape: tuple[int, int], off: int,
                            supersample: int) -> np.ndarray:
    """Mark coverage on the reference grid (+ ``off``), rendered at ``supersample``× and averaged.

    The shared renderer snaps thick lines and marker patches to whole canvas pixels, so it is
    exact only where the marks fall on integer canvas positions (e.g. 10 px/mm for the default
    layout at 1/0.3 px/mm × 3); rendering finer and area-averaging keeps that error ≤ 0.5/s px.
    """
    s = int(supersample)
    h, w = shape
    A = np.array([[s, 0, (s - 1) / 2.0 + s * off], [0, s, (s - 1) / 2.0 + s * off], [0, 0, 1.0]])
    big = render_marks(layout, (h * s, w * s), A)
    out = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA) if s > 1 else big
    out.setflags(write=False)  # cached: shared between calls
    return out


def build_template(reference_ink: np.ndarray, layout: SheetLayout | None, content: str,
                   blur_sigma: float = 1.2, mark_pad_px: float = 6.0, use_aruco: bool = False,
                   supersample: int = 3) -> Template:
    """Template for ``content`` ∈ {"marks", "drawing", "both"}.

    "marks": the layout's registration marks outside the drawing area (crosses; ArUco too if
    ``use_aruco``), masked to their neighbourhoods — independent of how well the robot drew,
    so a thick, thin or broken execution cannot pull the homography. "drawing": the target
    ink inside the image rectangle — the thesis's choice, for photos without marks.
    """
    from dataclasses import replace

    h, w = reference_ink.shape
    use_marks = content in ("marks", "both") and layout is not None and (layout.use_crosses or use_aruco)
    off = 8
    if use_marks:
        # just wide enough for the marks used: the crosses sit close around the drawing, and
        # every template pixel costs ECC time
        pad = layout.cross_arm_mm * layout.px_per_mm + 2 * mark_pad_px + 4
        reach = layout.cross_inset_mm * layout.px_per_mm + pad if layout.use_crosses else 0.0
        if use_aruco and layout.use_aruco:
            reach = layout.margin_px + 2
        off = int(np.ceil(min(reach, layout.margin_px + 2)))
    H_, W_ = h + 2 * off, w + 2 * off
    cov = np.zeros((H_, W_), np.float32)
    mask = np.zeros((H_, W_), np.uint8)
    if use_marks:
        lay = replace(layout, use_aruco=use_aruco and layout.use_aruco)
        marks = _render_marks_precisely(lay, (H_, W_), off, supersample).copy()
        marks[off:off + h, off:off + w] = 0.0  # marks inside the drawing area may be inked over
        cov = np.maximum(cov, marks)
        k = int(2 * mark_pad_px + 1)
        mask = cv2.dilate((marks > 0.05).astype(np.uint8),
                          cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
        mask[off:off + h, off:off + w] = 0
    if content in ("drawing", "both"):
        cov[off:off + h, off:off + w] = reference_ink.astype(np.float32)
        mask[off:off + h, off:off + w] = 1
    img = 1.0 - cov
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    return Template(img.astype(np.float32), mask, float(off))


def width_matched_template(reference_ink: np.ndarray, delta_px: float, blur_sigma: float = 1.2,
                           off: int = 8) -> Template:
    """Drawing template with every stroke grown (``delta_px`` > 0) or thinned by ``delta_px`` in
    width, by the signed distance to the original's ink edge.

    ECC against strokes of another width is pulled along the drawing's weakly constrained
    directions (a thicker execution moved the corners ~4 px); against a template of the
    execution's width it is not.
    """
    ink = np.asarray(reference_ink, bool)
    h, w = ink.shape
    din = cv2.distanceTransform(np.pad(ink.astype(np.uint8), 1), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    dout = cv2.distanceTransform((~ink).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    signed = np.where(ink, din - 0.5, 0.5 - dout)
    cov = np.clip(signed + 0.5 + delta_px / 2.0, 0.0, 1.0).astype(np.float32)
    img = np.ones((h + 2 * off, w + 2 * off), np.float32)
    img[off:off + h, off:off + w] = 1.0 - cov
    mask = np.zeros(img.shape, np.uint8)
    mask[off:off + h, off:off + w] = 1
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    return Template(img, mask, float(off))


def _scale(level: int) -> np.ndarray:
    s = 0.5 ** level
    return np.diag([s, s, 1.0])


def ecc_refine(template: Template, input_image: np.ndarray, H0: np.ndarray, levels: int = 3,
               iterations: int = 40, eps: float = 1e-5, gauss_size: int = 1,
               finest_level: int = 0) -> EccResult:
    """Refine ``H0`` (captured → reference) by ECC on a pyramid, coarsest level first.

    ``input_image`` is the camera reflectance (float32). pyrDown halves coordinates exactly
    (pixel centres at integers), so a warp moves between levels as ``S W S⁻¹``.
    """
    T = np.array([[1, 0, template.offset], [0, 1, template.offset], [0, 0, 1.0]])
    # ECC warps template coords to input coords: W = (T · H)⁻¹
    W = np.linalg.inv(T @ H0)
    W /= W[2, 2]
    tpyr, mpyr, ipyr = [template.image], [template.mask], [input_image.astype(np.float32)]
    for _ in range(levels - 1):
        tpyr.append(cv2.pyrDown(tpyr[-1]))
        mpyr.append(cv2.resize(mpyr[-1], (tpyr[-1].shape[1], tpyr[-1].shape[0]),
                                interpolation=cv2.INTER_NEAREST))
        ipyr.append(cv2.pyrDown(ipyr[-1]))
    best = W.copy()
    rho = -1.0
    done = 0
    msg = ""
    converged = True
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, iterations, eps)
    for lev in range(levels - 1, finest_level - 1, -1):
        S = _scale(lev)
        Wl = (S @ best @ np.linalg.inv(S)).astype(np.float32)
        imask = np.ones(ipyr[lev].shape, np.uint8)
        try:
            rho, Wl = cv2.findTransformECCWithMask(tpyr[lev], ipyr[lev], mpyr[lev], imask, Wl,
                                                   cv2.MOTION_HOMOGRAPHY, crit, gauss_size)
        except cv2.error as exc:
            converged = False
            first = str(exc).strip().splitlines()[-1] if str(exc).strip() else "cv2.error"
            msg = f"ECC did not converge at pyramid level {lev} ({first}); kept the estimate before it"
            break
        Wn = np.linalg.inv(S) @ Wl.astype(np.float64) @ S
        if not np.all(np.isfinite(Wn)):
            converged = False
            msg = f"ECC diverged at pyramid level {lev}; kept the estimate before it"
            break
        best = Wn / Wn[2, 2]
        done += 1
    H = np.linalg.inv(T) @ np.linalg.inv(best)
    return EccResult(H / H[2, 2], converged, float(rho), done, msg)
