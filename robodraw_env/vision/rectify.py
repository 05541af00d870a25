"""Rectify the camera's view of the sheet into the original's frame (thesis ch. 4).

``rectify`` finds H (captured px → reference px) from geometry first, content last:

1. the sheet's registration marks (ArUco + crosses), when printed and found;
2. else the sheet's own edges near rough corners (``sheet_edges``): four robust line fits,
   sub-pixel corners, then an ECC refinement on the drawing that may move the sheet corners
   only within the edge fit's uncertainty — an execution unlike its target (thick, thin,
   broken, offset) cannot pull H;
3. else (``method="ecc"``) the rough corners and ECC on the drawing, or the thesis's GA.

Every result says what produced it, its geometric residual and a confidence; when the result
is not to be trusted (a side of the sheet cut off, no edge contrast, bent edges) it says why
with ``converged=False`` — the CLI then exits non-zero rather than reporting success.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from robodraw_core.errors import ConfigError, InputError
from robodraw_env.vision.binarize import ink_mask, reflectance, to_gray
from robodraw_env.vision.dlt import dlt_homography
from robodraw_env.vision.ga import GAConfig, InkObjective, ga_refine_staged
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.markers import marker_homography, refine_crosses_ecc
from robodraw_env.vision.refine import build_template, ecc_refine
from robodraw_env.vision.sheet_edges import EdgeConfig, EdgeFit, fit_sheet_edges

METHODS = ("auto", "dlt", "edges", "ecc", "ga")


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
    # geometric residual of what fixed H: RMS px of the marks' reprojection or of the sheet's
    # edge points about their lines (nan when only content was used)
    residual_px: float = float("nan")
    confidence: float = 0.0  # 0 (refused) .. 1; see ``_confidence``
    corner_sigma_px: float = float("nan")  # worst sheet-corner standard deviation (edges)
    ink_shift_px: float = 0.0  # how far the ink refinement wanted to move a sheet corner

    def to_dict(self) -> dict:
        def num(x: float) -> float | None:
            return None if not np.isfinite(x) else round(float(x), 5)

        return {"H": np.asarray(self.H, float).round(10).tolist(), "method": self.method,
                "cost": float(self.cost), "initial_cost": float(self.initial_cost),
                "seconds": round(float(self.seconds), 4), "converged": bool(self.converged),
                "message": self.message, "n_correspondences": int(self.n_correspondences),
                "residual_px": num(self.residual_px), "confidence": round(float(self.confidence), 4),
                "corner_sigma_px": num(self.corner_sigma_px),
                "ink_shift_px": round(float(self.ink_shift_px), 4)}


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
    # sheet edges (plain sheets): the edge search, then a translation ECC on the drawing
    # (edge_ink_levels 0 = edges alone) whose move of each sheet corner is clipped to
    # edge_trust_sigma times that corner's standard deviation (at least edge_trust_min_px)
    edges: EdgeConfig = EdgeConfig()
    edge_ink_levels: int = field(default=1, metadata={"range": (0, 1)})
    edge_trust_sigma: float = field(default=1.0, metadata={"range": (0.0, 100.0)})
    edge_trust_min_px: float = field(default=0.02, metadata={"range": (0.0, 100.0)})
    # the ink "disagrees" with the geometry beyond this (px at a sheet corner): reported
    edge_disagree_px: float = field(default=1.0, metadata={"range": (0.0, 1000.0)})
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


def _check_corners(corners: np.ndarray | None, name: str = "corners") -> np.ndarray | None:
    if corners is None:
        return None
    c = np.asarray(corners, float)
    if c.shape != (4, 2):
        raise InputError(f"{name}: expected 4 (x, y) points (TL, TR, BR, BL), got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise InputError(f"{name}: expected finite coordinates, got {c.tolist()}")
    return c


def _edge_confidence(fit: EdgeFit, cfg: EdgeConfig) -> float:
    """0..1: the weakest of the edge evidence terms (inliers, coverage, straightness, σ)."""
    if not fit.ok:
        return 0.0
    full = max(1.0 - 2.0 * cfg.end_margin, 1e-6)
    terms = [1.0 - fit.residual_px / cfg.max_residual_px,
             1.0 - float(np.max(fit.corner_sigma_px)) / cfg.max_corner_sigma_px]
    for sd in fit.sides:
        if sd is not None:
            terms += [sd.inlier_fraction, min(1.0, sd.coverage / full)]
    return float(np.clip(min(terms), 0.0, 1.0))


def _signed_area_ok(q: np.ndarray) -> bool:
    """Corners in TL, TR, BR, BL (clockwise in the image) order, enclosing some area."""
    x, y = q[:, 0], q[:, 1]
    return bool(0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) > 100.0)


def _marks_residual(H: np.ndarray, corr) -> float:
    """RMS reprojection error (reference px) of the marks' correspondences under ``H``."""
    from robodraw_env.vision.dlt import apply_homography

    if corr is None or len(corr) == 0:
        return float("nan")
    r = apply_homography(H, corr.captured) - corr.reference
    return float(np.sqrt(np.mean(np.sum(r ** 2, axis=1))))


def _refine_on_edges(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, H: np.ndarray,
                     rough_sheet: np.ndarray, with_ink: bool, cfg: RectifyConfig) -> dict:
    """Sheet-edge homography, then an ink refinement clipped to the edges' uncertainty."""
    from robodraw_env.vision.dlt import apply_homography

    sheet_ref = layout.sheet_corners_px()
    fit = fit_sheet_edges(cap, rough_sheet, cfg.edges)
    out = {"fit": fit, "H": H, "how": "corners", "converged": False, "shift": 0.0,
           "confidence": 0.0, "residual": fit.residual_px,
           "sigma": float(np.max(fit.corner_sigma_px))}
    if not fit.ok:
        out["message"] = (f"refused: the sheet's edges cannot be trusted ({fit.message}); H is "
                          f"only the rough corners' (use markers, fix the view, or --method ecc "
                          f"to align on the drawing alone, unchecked)")
        return out
    He = dlt_homography(fit.corners, sheet_ref)
    out.update(H=He, how="edges", converged=True, confidence=_edge_confidence(fit, cfg.edges))
    sig = fit.corner_sigma_px
    msg = (f"sheet edges: corners ±{float(sig.max()):.3f} px, RMS {fit.residual_px:.3f} px "
           f"about the lines")
    if with_ink and cfg.edge_ink_levels > 0:
        H_ink, why = _ink_translation(cap, ref, layout, He, cfg)
        if H_ink is not None:
            c_ink = apply_homography(np.linalg.inv(H_ink), sheet_ref)
            d = c_ink - fit.corners
            dist = np.linalg.norm(d, axis=1)
            trust = np.maximum(cfg.edge_trust_sigma * sig, cfg.edge_trust_min_px)
            scale = np.minimum(1.0, trust / np.maximum(dist, 1e-12))
            out["shift"] = float(dist.max())
            out["H"] = dlt_homography(fit.corners + d * scale[:, None], sheet_ref)
            out["how"] = "edges+ecc"
            msg += f"; ECC on the drawing moved the corners {float((dist * scale).max()):.3f} px"
            if dist.max() > cfg.edge_disagree_px:
                msg += (f" (it wanted {float(dist.max()):.2f} px: the drawing disagrees with the "
                        f"sheet's edges — an execution unlike its target, or a drawing placed "
                        f"elsewhere on the sheet; kept the edges' geometry)")
        else:
            msg += f"; ECC on the drawing did not converge ({why}), kept the edges' estimate"
    out["message"] = msg
    return out


def _ink_translation(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, H: np.ndarray,
                     cfg: RectifyConfig) -> tuple[np.ndarray | None, str]:
    """ECC of the rectified drawing against the target, translation only (in the reference frame).

    The edges fix perspective; a small drawing constrains only its position well, so a full
    homography ECC on it drifts along the directions it cannot see (the far sheet corners
    moved by pixels). A translation is what ink can measure and the sheet edges cannot: the
    drawing sitting a little off its layout position.
    """
    tmpl = build_template(ref, layout, "drawing", cfg.ecc_template_blur)
    off = tmpl.offset
    T = np.array([[1, 0, off], [0, 1, off], [0, 0, 1.0]])
    Hh, Ww = tmpl.image.shape
    rect = cv2.warpPerspective(reflectance(cap, cfg.ink_stroke_px), T @ H, (Ww, Hh),
                               flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    W = np.eye(2, 3, dtype=np.float32)
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, cfg.ecc_iterations, cfg.ecc_eps)
    try:
        _, W = cv2.findTransformECCWithMask(tmpl.image, rect.astype(np.float32), tmpl.mask,
                                            np.ones(rect.shape, np.uint8), W, cv2.MOTION_TRANSLATION,
                                            crit, 5)
    except cv2.error as exc:
        return None, (str(exc).strip().splitlines() or ["cv2.error"])[-1]
    t = W[:, 2].astype(float)
    if not np.all(np.isfinite(t)):
        return None, "diverged"
    return np.array([[1, 0, -t[0]], [0, 1, -t[1]], [0, 0, 1.0]]) @ H, ""


def rectify(captured: np.ndarray, reference: np.ndarray, layout: SheetLayout | None = None,
            corners: np.ndarray | None = None, method: str = "auto",
            config: RectifyConfig | None = None, rng: np.random.Generator | None = None,
            sheet_corners: np.ndarray | None = None) -> Rectification:
    """H (captured → reference px) and how it was found.

    ``captured``: uint8 (H, W) or (H, W, 3) RGB camera image, already undistorted if the lens
    distorts (``lens.Lens.undistort``); ``reference``: the target image (bool ink mask or uint8
    grey). Rough positions in ``captured``, TL, TR, BR, BL: ``corners`` of the reference image,
    or ``sheet_corners`` of the sheet itself (what one can click on a plain sheet).
    ``method``: "auto" (markers when found, else the sheet's edges plus a bounded ink
    refinement), "edges" (edges alone), "ecc" (markers or corners, then ECC on the content),
    "ga" (the thesis's GA), "dlt" (markers, else corners, no refinement).
    """
    from robodraw_env.vision.dlt import apply_homography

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
    sheet_corners = _check_corners(sheet_corners, "sheet_corners")
    if corners is not None and sheet_corners is not None:
        raise InputError("give either the image's corners or the sheet's corners, not both")
    img_corners = layout.image_corners_px()
    sheet_ref = layout.sheet_corners_px()

    # --- the starting estimate ---------------------------------------------------------------
    H0_corners = None
    if corners is not None:
        H0_corners = dlt_homography(corners, img_corners)
    elif sheet_corners is not None:
        H0_corners = dlt_homography(sheet_corners, sheet_ref)
    H = None
    start = ""
    n_corr = 0
    corr = None
    if cfg.use_markers and (layout.use_aruco or layout.use_crosses):
        Hm, corr, source = marker_homography(cap, layout, H0_corners)
        if Hm is not None:
            H, start, n_corr = Hm, source, len(corr)
        else:
            corr = None
    found_sheet = False
    if H is None and H0_corners is None and method in ("auto", "edges"):
        from robodraw_env.vision.sheet_edges import find_sheet_quads

        quads = find_sheet_quads(cap)  # nobody clicked: the sheet's outline gives rough corners
        good = None
        for quad in quads:
            for _ in range(2):  # an outline cut short at a dim corner: start again from the fit
                f = fit_sheet_edges(cap, quad, cfg.edges)
                if f.ok:
                    good = quad
                    break
                if not np.all(np.isfinite(f.corners)) or not _signed_area_ok(f.corners):
                    break
                quad = f.corners
            if good is not None:
                break
        if quads:  # the first whose edges fit, else the largest (refused below, with the reason)
            sheet_corners, found_sheet = (good if good is not None else quads[0]), True
            H0_corners = dlt_homography(sheet_corners, sheet_ref)
    if H is None:
        if H0_corners is None:
            raise InputError("no registration marks and no sheet outline found in the captured "
                             "image; give the sheet's corners (--sheet-corners) or the reference "
                             "image's corners (--corners), x1,y1,...,x4,y4 (TL, TR, BR, BL)")
        H, start, n_corr = H0_corners, "corners", 4

    initial = overlap_cost(cap, ref, H, cfg.objective, cfg.ink_stroke_px)
    H_start = H.copy()
    converged, msg, how = True, "", start
    content = ""
    residual, confidence, sigma, shift = float("nan"), 0.0, float("nan"), 0.0
    if start != "corners":
        residual = _marks_residual(H, corr)
    if method == "dlt":
        confidence = 0.1 if start == "corners" else float(np.clip(1.0 - residual, 0.0, 1.0))
    elif method == "ga":
        if corners is not None:  # the GA displaces the hand-picked points (thesis §4.3)
            rough, start = corners, "corners"
            H_start = H0_corners
            initial = overlap_cost(cap, ref, H_start, cfg.objective, cfg.ink_stroke_px)
        else:  # ... or the image corners as the markers (or the sheet corners) place them
            rough = apply_homography(np.linalg.inv(H), img_corners)
        cap_ink = ink_mask(cap, stroke_px=cfg.ink_stroke_px)
        obj = InkObjective(cap_ink, ref, rng, cfg.ga.max_points, cfg.objective)
        res = ga_refine_staged(rough, img_corners, obj, cfg.ga, rng)
        H, how = res.H, f"{start}+ga"
        msg = f"GA: {res.evaluations} evaluations, objective {res.initial_cost:.0f} -> {res.cost:.0f}"
        confidence = 0.5 * max(0.0, 1.0 - res.cost / max(res.initial_cost, 1e-9))
        residual = float("nan")
    elif method == "edges" or (method == "auto" and start == "corners"):
        rough_sheet = sheet_corners if (sheet_corners is not None and start == "corners") else \
            apply_homography(np.linalg.inv(H), sheet_ref)
        e = _refine_on_edges(cap, ref, layout, H, rough_sheet, method == "auto", cfg)
        H, how, converged, msg = e["H"], e["how"], e["converged"], e["message"]
        residual, confidence, sigma, shift = e["residual"], e["confidence"], e["sigma"], e["shift"]
        if how.startswith("edges"):
            n_corr = sum(len(sd.points) for sd in e["fit"].sides if sd is not None)
        if found_sheet:
            how, msg = f"outline+{how}", f"sheet outline found without corners; {msg}"
        content = "edges"
    else:  # ecc, auto with marks
        content = cfg.ecc_content
        if content == "auto":
            content = "marks" if start in ("markers", "crosses") else "drawing"
        if content in ("marks", "both") and start == "corners":
            content = "drawing"  # no marks were found: nothing to align them to
        if content == "marks" and not cfg.ecc_marks_global:
            # ECC per cross (translation, in patches rectified by H), then DLT of the centres
            Hc, corr_c, msg = refine_crosses_ecc(cap, layout, H, passes=cfg.ecc_cross_passes,
                                                 paper_px=cfg.ecc_marks_paper_px,
                                                 blur_sigma=cfg.ecc_template_blur)
            if msg:
                converged, msg = False, f"cross ECC: {msg} ({start} estimate)"
            else:
                H, how, n_corr, corr = Hc, f"{start}+ecc", len(corr_c), corr_c
                msg = f"ECC on {len(corr_c)} registration crosses"
            residual = _marks_residual(H, corr)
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
            if start == "corners":  # content alone: nothing geometric checks it
                confidence = 0.5 * max(0.0, res.rho)
                msg += " (content only: no geometric check)"
        if start != "corners" and converged:
            confidence = float(np.clip(1.0 - residual, 0.0, 1.0)) * min(1.0, n_corr / 8.0)
    cost = overlap_cost(cap, ref, H, cfg.objective, cfg.ink_stroke_px)
    if method in ("ecc", "auto") and content not in ("marks", "edges") and cost > initial and converged:
        # content alignment made the overlap worse than the start: trust the start and say so
        msg = (f"ECC increased the objective ({initial:.0f} -> {cost:.0f}); kept the {start} estimate")
        converged, how, H, cost = False, start, H_start, initial
        confidence = 0.0
    return Rectification(H=H / H[2, 2], method=how, cost=cost, initial_cost=initial,
                         seconds=time.perf_counter() - t0, converged=converged, message=msg,
                         n_correspondences=n_corr, residual_px=residual, confidence=confidence,
                         corner_sigma_px=sigma, ink_shift_px=shift)
