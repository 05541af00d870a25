"""Rectify the camera's view of the sheet into the original's frame (thesis ch. 4).

``rectify`` finds H (captured px → reference px): a start from the sheet's markers (ArUco +
crosses) or from four rough corners, then a refinement — ECC on normalised images (fast, the
default) or the thesis's GA. Every result says what produced it and whether the refinement
converged; when ECC fails, the best estimate so far is kept and the message says so.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from planners.errors import ConfigError, InputError
from robodraw_env.vision.binarize import ink_mask, reflectance, to_gray
from robodraw_env.vision.dlt import dlt_homography
from robodraw_env.vision.ga import GAConfig, InkObjective, ga_refine_staged
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.markers import marker_homography, refine_crosses_ecc
from robodraw_env.vision.refine import build_template, ecc_refine

METHODS = ("auto", "dlt", "ga", "ecc")


@dataclass
class Rectification:
    H: np.ndarray  # 3x3, captured px -> reference (target image) px
    method: str  # what actually produced H ("markers+ecc", "corners+ga", ...)
    cost: float  # objective after refinement
    initial_cost: float  # objective of the starting estimate
    seconds: float
    converged: bool
    message: str = ""
    n_correspondences: int = 0

    def to_dict(self) -> dict:
        return {"H": np.asarray(self.H, float).round(10).tolist(), "method": self.method,
                "cost": float(self.cost), "initial_cost": float(self.initial_cost),
                "seconds": round(float(self.seconds), 4), "converged": bool(self.converged),
                "message": self.message, "n_correspondences": int(self.n_correspondences)}


@dataclass(frozen=True)
class RectifyConfig:
    """Rectification settings (``configs/vision.yaml`` section ``rectify``)."""

    method: str = "auto"  # auto | dlt | ga | ecc
    objective: str = "symmetric"  # symmetric (O_r + R_o) | thesis (Eqn 4.3: O_r alone)
    use_markers: bool = True  # look for ArUco markers and crosses of the layout
    ink_stroke_px: float = field(default=24.0, metadata={"range": (2.0, 200.0)})  # > widest stroke
    # ECC: template content, pyramid, stopping
    # auto: the registration marks when they were found (unbiased by the execution), else the
    # target drawing | marks | drawing | both
    ecc_content: str = "auto"
    ecc_levels: int = field(default=5, metadata={"range": (1, 8)})  # pyramid on the drawing
    ecc_marks_levels: int = field(default=2, metadata={"range": (1, 8)})  # on thin marks: few
    ecc_marks_aruco: bool = False  # put the ArUco squares in the marks template too
    # paper-level kernel for ECC on the marks: just wider than the 2 px crosses; a wider one
    # lets the table edge and the lighting's curvature bias the crosses (0.07 -> 0.12 px)
    ecc_marks_paper_px: float = field(default=10.0, metadata={"range": (2.0, 200.0)})
    # marks: ECC per cross + DLT (fast, default) or one homography ECC on all marks at once
    ecc_marks_global: bool = False
    ecc_cross_passes: int = field(default=2, metadata={"range": (1, 10)})
    ecc_iterations: int = field(default=40, metadata={"range": (1, 1000)})
    ecc_eps: float = field(default=1e-5, metadata={"range": (0.0, 1.0)})
    ecc_gauss_size: int = field(default=1, metadata={"range": (1, 31)})
    ecc_template_blur: float = field(default=1.2, metadata={"range": (0.0, 10.0)})
    # drawing ECC: if the execution's strokes are wider/thinner than the original's by more
    # than this (px), align again to a template of the execution's width (0 = off)
    ecc_width_match_px: float = field(default=0.75, metadata={"range": (0.0, 100.0)})
    ga: GAConfig = GAConfig()

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"rectify.method: expected one of {list(METHODS)}, got {self.method!r}")
        if self.objective not in ("symmetric", "thesis"):
            raise ConfigError(f"rectify.objective: expected 'symmetric' or 'thesis', got {self.objective!r}")
        if self.ecc_content not in ("auto", "drawing", "both", "marks"):
            raise ConfigError(f"rectify.ecc_content: expected auto, drawing, both or marks, "
                              f"got {self.ecc_content!r}")
        if self.ecc_gauss_size % 2 == 0:
            raise ConfigError(f"rectify.ecc_gauss_size: expected an odd number, got {self.ecc_gauss_size}")


def reference_ink(reference: np.ndarray) -> np.ndarray:
    """The original's ink as a bool mask (bool passes through; grey/RGB: ink is dark)."""
    a = np.asarray(reference)
    if a.dtype == bool:
        if a.ndim != 2:
            raise InputError(f"reference: a bool mask must be 2-D, got shape {a.shape}")
        return a
    g = to_gray(a)
    if g.size == 0:
        raise InputError("reference: empty image")
    lo, hi = float(g.min()), float(g.max())
    if hi - lo < 1e-6:
        return np.zeros(g.shape, bool)
    return g < (lo + hi) / 2.0  # the original is a clean image: mid-grey threshold


def warp_to_reference(captured: np.ndarray, H: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The camera image resampled into the reference frame (``shape`` = (height, width))."""
    a = np.asarray(captured)
    if a.dtype == bool:
        out = cv2.warpPerspective(a.astype(np.uint8) * 255, np.asarray(H, float), (shape[1], shape[0]),
                                  flags=cv2.INTER_LINEAR, borderValue=0)
        return out >= 128
    return cv2.warpPerspective(a, np.asarray(H, float), (int(shape[1]), int(shape[0])),
                               flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def overlap_cost(captured: np.ndarray, ref_ink: np.ndarray, H: np.ndarray, objective: str,
                 stroke_px: float = 24.0) -> float:
    """o(H) on the rectified image itself: O_r (thesis) or O_r + R_o (symmetric)."""
    rect = warp_to_reference(to_gray(captured), H, ref_ink.shape)
    ex = ink_mask(rect, stroke_px=stroke_px)
    O_r = int(np.count_nonzero(ex & ~ref_ink))
    R_o = int(np.count_nonzero(ref_ink & ~ex))
    return float(O_r if objective == "thesis" else O_r + R_o)


def _match_widths(cap: np.ndarray, ref: np.ndarray, H: np.ndarray, cfg: RectifyConfig
                  ) -> tuple[np.ndarray, str]:
    """Re-run drawing ECC against a template of the execution's stroke width, if it differs."""
    from robodraw_env.vision.refine import width_matched_template
    from robodraw_env.vision.width import median_width_px

    w_ref = median_width_px(ref)
    refl = reflectance(cap, cfg.ink_stroke_px)
    delta = 0.0
    note = ""
    for _ in range(2):
        w_ex = median_width_px(ink_mask(warp_to_reference(to_gray(cap), H, ref.shape), cfg.ink_stroke_px))
        if abs(w_ex - w_ref - delta) <= cfg.ecc_width_match_px:
            break
        delta = w_ex - w_ref
        tmpl = width_matched_template(ref, delta, cfg.ecc_template_blur)
        res = ecc_refine(tmpl, refl, H, levels=3, iterations=cfg.ecc_iterations, eps=cfg.ecc_eps,
                         gauss_size=cfg.ecc_gauss_size)
        if res.levels_done == 0 or not res.converged:
            return H, f"; width-matched ECC failed ({res.message}), kept the plain ECC estimate"
        H = res.H
        note = f"; template matched to the execution's strokes ({delta:+.1f} px wide)"
    return H, note


def _check_corners(corners: np.ndarray | None) -> np.ndarray | None:
    if corners is None:
        return None
    c = np.asarray(corners, float)
    if c.shape != (4, 2):
        raise InputError(f"corners: expected 4 (x, y) points (TL, TR, BR, BL), got shape {c.shape}")
    return c


def rectify(captured: np.ndarray, reference: np.ndarray, layout: SheetLayout | None = None,
            corners: np.ndarray | None = None, method: str = "auto",
            config: RectifyConfig | None = None, rng: np.random.Generator | None = None) -> Rectification:
    """H (captured → reference px) and how it was found.

    ``captured``: uint8 (H, W) or (H, W, 3) RGB camera image; ``reference``: the target image
    (bool ink mask or uint8 grey); ``corners``: (4, 2) rough positions in ``captured`` of the
    reference image's TL, TR, BR, BL corners. ``method``: "dlt" (markers, else corners, no
    refinement), "ecc", "ga", or "auto" (markers when found, else corners, then ECC).
    """
    t0 = time.perf_counter()
    cfg = config or RectifyConfig()
    if method not in METHODS:
        raise InputError(f"method: expected one of {list(METHODS)}, got {method!r}")
    rng = rng if rng is not None else np.random.default_rng(0)
    cap = np.asarray(captured)
    if cap.ndim not in (2, 3) or cap.shape[0] < 16 or cap.shape[1] < 16:
        raise InputError(f"captured: expected an (H, W) or (H, W, 3) image, got shape {cap.shape}")
    ref = reference_ink(reference)
    if not ref.any():
        raise InputError("reference: no ink found; nothing to rectify against")
    h, w = ref.shape
    if layout is None:
        layout = SheetLayout((w, h), 1 / 0.3)
    elif tuple(layout.image_size) != (w, h):
        raise InputError(f"layout: image_size {tuple(layout.image_size)} does not match the "
                         f"reference image ({w}, {h})")
    corners = _check_corners(corners)
    img_corners = layout.image_corners_px()

    # --- the starting estimate ---------------------------------------------------------------
    H0_corners = dlt_homography(corners, img_corners) if corners is not None else None
    H = None
    start = ""
    n_corr = 0
    if cfg.use_markers and (layout.use_aruco or layout.use_crosses):
        Hm, corr, source = marker_homography(cap, layout, H0_corners)
        if Hm is not None:
            H, start, n_corr = Hm, source, len(corr)
    if H is None:
        if H0_corners is None:
            raise InputError("no registration marks found in the captured image; give the "
                             "reference image's corners with --corners x1,y1,...,x4,y4")
        H, start, n_corr = H0_corners, "corners", 4

    initial = overlap_cost(cap, ref, H, cfg.objective, cfg.ink_stroke_px)
    H_start = H.copy()
    converged, msg, how = True, "", start
    content = ""
    if method == "dlt":
        pass
    elif method == "ga":
        from robodraw_env.vision.dlt import apply_homography

        if corners is not None:  # the GA displaces the hand-picked points (thesis §4.3)
            rough, start = corners, "corners"
            H_start = H0_corners
            initial = overlap_cost(cap, ref, H_start, cfg.objective, cfg.ink_stroke_px)
        else:  # ... or the image corners as the markers place them
            rough = apply_homography(np.linalg.inv(H), img_corners)
        cap_ink = ink_mask(cap, stroke_px=cfg.ink_stroke_px)
        obj = InkObjective(cap_ink, ref, rng, cfg.ga.max_points, cfg.objective)
        res = ga_refine_staged(rough, img_corners, obj, cfg.ga, rng)
        H, how = res.H, f"{start}+ga"
        msg = f"GA: {res.evaluations} evaluations, objective {res.initial_cost:.0f} -> {res.cost:.0f}"
    else:  # ecc, auto
        content = cfg.ecc_content
        if content == "auto":
            content = "marks" if start in ("markers", "crosses") else "drawing"
        if content in ("marks", "both") and start == "corners":
            content = "drawing"  # no marks were found: nothing to align them to
        if content == "marks" and not cfg.ecc_marks_global:
            # ECC per cross (translation, in patches rectified by H), then DLT of the centres
            Hc, corr, msg = refine_crosses_ecc(cap, layout, H, passes=cfg.ecc_cross_passes,
                                               paper_px=cfg.ecc_marks_paper_px,
                                               blur_sigma=cfg.ecc_template_blur)
            if msg:
                converged, msg = False, f"cross ECC: {msg} ({start} estimate)"
            else:
                H, how, n_corr = Hc, f"{start}+ecc", len(corr)
                msg = f"ECC on {len(corr)} registration crosses"
        else:
            tmpl = build_template(ref, layout, content, cfg.ecc_template_blur,
                                  use_aruco=cfg.ecc_marks_aruco)
            levels = cfg.ecc_marks_levels if content == "marks" else cfg.ecc_levels
            paper_px = cfg.ecc_marks_paper_px if content == "marks" else cfg.ink_stroke_px
            res = ecc_refine(tmpl, reflectance(cap, paper_px), H, levels=levels,
                             iterations=cfg.ecc_iterations, eps=cfg.ecc_eps,
                             gauss_size=cfg.ecc_gauss_size)
            converged, msg = res.converged, res.message
            if res.levels_done > 0:
                H, how = res.H, f"{start}+ecc"
                msg = msg or f"ECC on the {'registration marks' if content == 'marks' else 'drawing'}"
                if content == "drawing" and converged and cfg.ecc_width_match_px > 0:
                    H, note = _match_widths(cap, ref, H, cfg)
                    msg += note
            else:
                msg = msg or "ECC did not run"
                msg += f"; kept the {start} estimate"
    cost = overlap_cost(cap, ref, H, cfg.objective, cfg.ink_stroke_px)
    if method in ("ecc", "auto") and content != "marks" and cost > initial and converged:
        # content alignment made the overlap worse than the start: trust the start and say so
        msg = (f"ECC increased the objective ({initial:.0f} -> {cost:.0f}); kept the {start} estimate")
        converged, how, H, cost = False, start, H_start, initial
    return Rectification(H=H / H[2, 2], method=how, cost=cost, initial_cost=initial,
                         seconds=time.perf_counter() - t0, converged=converged, message=msg,
                         n_correspondences=n_corr)

