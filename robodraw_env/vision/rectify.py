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
from robodraw_env.vision.dlt import apply_homography, dlt_homography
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
                "residual_px": num(self.residual_px),
                "confidence": round(float(self.confidence), 4),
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
            raise ConfigError(f"rectify.method: expected one of {list(METHODS)}, "
                              f"got {self.method!r}")
        if self.objective not in ("symmetric", "thesis"):
            raise ConfigError(f"rectify.objective: expected 'symmetric' or 'thesis', "
                              f"got {self.objective!r}")
        if self.ecc_content not in ("auto", "drawing", "both", "marks"):
            raise ConfigError(f"rectify.ecc_content: expected auto, drawing, both or marks, "
                              f"got {self.ecc_content!r}")
        if self.ecc_gauss_size % 2 == 0:
            raise ConfigError(f"rectify.ecc_gauss_size: expected an odd number, "
                              f"got {self.ecc_gauss_size}")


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
        out = cv2.warpPerspective(a.astype(np.uint8) * 255, np.asarray(H, float),
                                  (shape[1], shape[0]), flags=cv2.INTER_LINEAR, borderValue=0)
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
        rect = warp_to_reference(to_gray(cap), H, ref.shape)
        w_ex = median_width_px(ink_mask(rect, cfg.ink_stroke_px))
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
    if corr is None or len(corr) == 0:
        return float("nan")
    r = apply_homography(H, corr.captured) - corr.reference
    return float(np.sqrt(np.mean(np.sum(r ** 2, axis=1))))


@dataclass
class _Start:
    """The starting estimate: H and what gave it, plus the rough corners known so far."""

    H: np.ndarray
    source: str  # "markers", "crosses" or "corners"
    n_corr: int
    corr: object | None  # the marks' correspondences (None without marks)
    H_corners: np.ndarray | None  # from the given (or found) rough corners
    sheet_corners: np.ndarray | None  # given, or found on the sheet's outline
    found_sheet: bool  # the sheet corners came from the outline search, not from the caller
    residual: float  # RMS px of the marks' reprojection (nan from corners)


@dataclass
class _Outcome:
    """What a refinement step made of the start (fields as in ``Rectification``)."""

    H: np.ndarray
    how: str
    n_corr: int
    converged: bool = True
    message: str = ""
    residual: float = float("nan")
    confidence: float = 0.0
    sigma: float = float("nan")
    shift: float = 0.0
    content: str = ""  # what the final H was aligned on ("edges", "marks", "drawing", ...)
    initial: float | None = None  # the objective's start, when the step restarted elsewhere


def _refine_on_edges(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, H: np.ndarray,
                     rough_sheet: np.ndarray, with_ink: bool, cfg: RectifyConfig,
                     n_corr: int) -> _Outcome:
    """Sheet-edge homography, then an ink refinement clipped to the edges' uncertainty."""
    fit = fit_sheet_edges(cap, rough_sheet, cfg.edges)
    out = _Outcome(H=H, how="corners", n_corr=n_corr, converged=False,
                   residual=fit.residual_px, sigma=float(np.max(fit.corner_sigma_px)),
                   content="edges")
    if not fit.ok:
        out.message = (f"refused: the sheet's edges cannot be trusted ({fit.message}); H is "
                       f"only the rough corners' (use markers, fix the view, or --method ecc "
                       f"to align on the drawing alone, unchecked)")
        return out
    sheet_ref = layout.sheet_corners_px()
    He = dlt_homography(fit.corners, sheet_ref)
    out.H, out.how, out.converged = He, "edges", True
    out.confidence = _edge_confidence(fit, cfg.edges)
    out.n_corr = sum(len(sd.points) for sd in fit.sides if sd is not None)
    msg = (f"sheet edges: corners ±{float(fit.corner_sigma_px.max()):.3f} px, RMS "
           f"{fit.residual_px:.3f} px about the lines")
    if with_ink and cfg.edge_ink_levels > 0:
        msg += _clip_ink_to_edges(cap, ref, layout, fit, He, cfg, out)
    out.message = msg
    return out


def _clip_ink_to_edges(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, fit: EdgeFit,
                       He: np.ndarray, cfg: RectifyConfig, out: _Outcome) -> str:
    """Let ECC on the drawing move each sheet corner only within the edge fit's uncertainty
    (an execution unlike its target cannot pull H); updates ``out``, returns the message tail."""
    H_ink, why = _ink_translation(cap, ref, layout, He, cfg)
    if H_ink is None:
        return f"; ECC on the drawing did not converge ({why}), kept the edges' estimate"
    sheet_ref = layout.sheet_corners_px()
    c_ink = apply_homography(np.linalg.inv(H_ink), sheet_ref)
    d = c_ink - fit.corners
    dist = np.linalg.norm(d, axis=1)
    trust = np.maximum(cfg.edge_trust_sigma * fit.corner_sigma_px, cfg.edge_trust_min_px)
    scale = np.minimum(1.0, trust / np.maximum(dist, 1e-12))
    out.shift = float(dist.max())
    out.H = dlt_homography(fit.corners + d * scale[:, None], sheet_ref)
    out.how = "edges+ecc"
    msg = f"; ECC on the drawing moved the corners {float((dist * scale).max()):.3f} px"
    if dist.max() > cfg.edge_disagree_px:
        msg += (f" (it wanted {float(dist.max()):.2f} px: the drawing disagrees with the "
                f"sheet's edges — an execution unlike its target, or a drawing placed "
                f"elsewhere on the sheet; kept the edges' geometry)")
    return msg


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
                                            np.ones(rect.shape, np.uint8), W,
                                            cv2.MOTION_TRANSLATION, crit, 5)
    except cv2.error as exc:
        return None, (str(exc).strip().splitlines() or ["cv2.error"])[-1]
    t = W[:, 2].astype(float)
    if not np.all(np.isfinite(t)):
        return None, "diverged"
    return np.array([[1, 0, -t[0]], [0, 1, -t[1]], [0, 0, 1.0]]) @ H, ""


def _checked_inputs(captured: np.ndarray, reference: np.ndarray, layout: SheetLayout | None,
                    corners: np.ndarray | None, sheet_corners: np.ndarray | None
                    ) -> tuple[np.ndarray, np.ndarray, SheetLayout, np.ndarray | None,
                               np.ndarray | None]:
    """The arrays ``rectify`` works on, refusing inconsistent inputs with a message."""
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
    return cap, ref, layout, corners, sheet_corners


def _find_sheet_outline(cap: np.ndarray, cfg: RectifyConfig) -> np.ndarray | None:
    """Rough sheet corners when nobody clicked: the first outline whose edges fit, else the
    largest (refused later, with the reason); None when no outline is seen at all."""
    from robodraw_env.vision.sheet_edges import find_sheet_quads

    quads = find_sheet_quads(cap)
    for quad in quads:
        q = quad
        for _ in range(2):  # an outline cut short at a dim corner: start again from the fit
            f = fit_sheet_edges(cap, q, cfg.edges)
            if f.ok:
                return q
            if not np.all(np.isfinite(f.corners)) or not _signed_area_ok(f.corners):
                break
            q = f.corners
    return quads[0] if quads else None


def _starting_estimate(cap: np.ndarray, layout: SheetLayout, corners: np.ndarray | None,
                       sheet_corners: np.ndarray | None, method: str,
                       cfg: RectifyConfig) -> _Start:
    """H from the registration marks when found, else from the rough corners (given, or the
    sheet's outline for the edge methods)."""
    H_corners = None
    if corners is not None:
        H_corners = dlt_homography(corners, layout.image_corners_px())
    elif sheet_corners is not None:
        H_corners = dlt_homography(sheet_corners, layout.sheet_corners_px())
    if cfg.use_markers and (layout.use_aruco or layout.use_crosses):
        Hm, corr, source = marker_homography(cap, layout, H_corners)
        if Hm is not None:
            return _Start(Hm, source, len(corr), corr, H_corners, sheet_corners, False,
                          _marks_residual(Hm, corr))
    found_sheet = False
    if H_corners is None and method in ("auto", "edges"):
        quad = _find_sheet_outline(cap, cfg)
        if quad is not None:
            sheet_corners, found_sheet = quad, True
            H_corners = dlt_homography(sheet_corners, layout.sheet_corners_px())
    if H_corners is None:
        raise InputError("no registration marks and no sheet outline found in the captured "
                         "image; give the sheet's corners (--sheet-corners) or the reference "
                         "image's corners (--corners), x1,y1,...,x4,y4 (TL, TR, BR, BL)")
    return _Start(H_corners, "corners", 4, None, H_corners, sheet_corners, found_sheet,
                  float("nan"))


def _dlt_only(st: _Start) -> _Outcome:
    """No refinement: the marks' (or corners') homography as it is."""
    confidence = 0.1 if st.source == "corners" else float(np.clip(1.0 - st.residual, 0.0, 1.0))
    return _Outcome(H=st.H, how=st.source, n_corr=st.n_corr, residual=st.residual,
                    confidence=confidence)


def _refine_ga(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, st: _Start,
               corners: np.ndarray | None, cfg: RectifyConfig,
               rng: np.random.Generator) -> _Outcome:
    """The thesis's GA, displacing the hand-picked points (thesis §4.3) or the image corners
    as the markers (or the sheet corners) place them."""
    img_corners = layout.image_corners_px()
    start, initial = st.source, None
    if corners is not None:
        rough, start = corners, "corners"
        initial = overlap_cost(cap, ref, st.H_corners, cfg.objective, cfg.ink_stroke_px)
    else:
        rough = apply_homography(np.linalg.inv(st.H), img_corners)
    cap_ink = ink_mask(cap, stroke_px=cfg.ink_stroke_px)
    obj = InkObjective(cap_ink, ref, rng, cfg.ga.max_points, cfg.objective)
    res = ga_refine_staged(rough, img_corners, obj, cfg.ga, rng)
    return _Outcome(H=res.H, how=f"{start}+ga", n_corr=st.n_corr,
                    message=f"GA: {res.evaluations} evaluations, objective "
                            f"{res.initial_cost:.0f} -> {res.cost:.0f}",
                    confidence=0.5 * max(0.0, 1.0 - res.cost / max(res.initial_cost, 1e-9)),
                    initial=initial)


def _refine_edges(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, st: _Start,
                  with_ink: bool, cfg: RectifyConfig) -> _Outcome:
    """The sheet's edges from its rough corners (as given or found, else where H puts them)."""
    if st.sheet_corners is not None and st.source == "corners":
        rough_sheet = st.sheet_corners
    else:
        rough_sheet = apply_homography(np.linalg.inv(st.H), layout.sheet_corners_px())
    out = _refine_on_edges(cap, ref, layout, st.H, rough_sheet, with_ink, cfg, st.n_corr)
    if st.found_sheet:
        out.how = f"outline+{out.how}"
        out.message = f"sheet outline found without corners; {out.message}"
    return out


def _ecc_content(cfg: RectifyConfig, source: str) -> str:
    """What the content ECC aligns: the marks when they were found (unbiased by the
    execution), else the drawing."""
    content = cfg.ecc_content
    if content == "auto":
        content = "marks" if source in ("markers", "crosses") else "drawing"
    if content in ("marks", "both") and source == "corners":
        content = "drawing"  # no marks were found: nothing to align them to
    return content


def _ecc_on_crosses(cap: np.ndarray, layout: SheetLayout, st: _Start,
                    cfg: RectifyConfig) -> _Outcome:
    """ECC per cross (translation, in patches rectified by H), then DLT of the centres."""
    Hc, corr_c, msg = refine_crosses_ecc(cap, layout, st.H, passes=cfg.ecc_cross_passes,
                                         paper_px=cfg.ecc_marks_paper_px,
                                         blur_sigma=cfg.ecc_template_blur)
    if msg:
        return _Outcome(H=st.H, how=st.source, n_corr=st.n_corr, converged=False,
                        message=f"cross ECC: {msg} ({st.source} estimate)",
                        residual=st.residual, content="marks")
    return _Outcome(H=Hc, how=f"{st.source}+ecc", n_corr=len(corr_c),
                    message=f"ECC on {len(corr_c)} registration crosses",
                    residual=_marks_residual(Hc, corr_c), content="marks")


def _ecc_on_template(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, st: _Start,
                     content: str, cfg: RectifyConfig) -> _Outcome:
    """Homography ECC on a template of the marks, the drawing or both."""
    tmpl = build_template(ref, layout, content, cfg.ecc_template_blur,
                          use_aruco=cfg.ecc_marks_aruco)
    levels = cfg.ecc_marks_levels if content == "marks" else cfg.ecc_levels
    paper_px = cfg.ecc_marks_paper_px if content == "marks" else cfg.ink_stroke_px
    res = ecc_refine(tmpl, reflectance(cap, paper_px), st.H, levels=levels,
                     iterations=cfg.ecc_iterations, eps=cfg.ecc_eps,
                     gauss_size=cfg.ecc_gauss_size)
    out = _Outcome(H=st.H, how=st.source, n_corr=st.n_corr, converged=res.converged,
                   message=res.message, residual=st.residual, content=content)
    if res.levels_done > 0:
        out.H, out.how = res.H, f"{st.source}+ecc"
        what = "registration marks" if content == "marks" else "drawing"
        out.message = out.message or f"ECC on the {what}"
        if content == "drawing" and out.converged and cfg.ecc_width_match_px > 0:
            out.H, note = _match_widths(cap, ref, out.H, cfg)
            out.message += note
    else:
        out.message = (out.message or "ECC did not run") + f"; kept the {st.source} estimate"
    if st.source == "corners":  # content alone: nothing geometric checks it
        out.confidence = 0.5 * max(0.0, res.rho)
        out.message += " (content only: no geometric check)"
    return out


def _refine_content(cap: np.ndarray, ref: np.ndarray, layout: SheetLayout, st: _Start,
                    cfg: RectifyConfig) -> _Outcome:
    """ECC on the content (the marks or the drawing), confidence from the marks' residual."""
    content = _ecc_content(cfg, st.source)
    if content == "marks" and not cfg.ecc_marks_global:
        out = _ecc_on_crosses(cap, layout, st, cfg)
    else:
        out = _ecc_on_template(cap, ref, layout, st, content, cfg)
    if st.source != "corners" and out.converged:
        out.confidence = (float(np.clip(1.0 - out.residual, 0.0, 1.0))
                          * min(1.0, out.n_corr / 8.0))
    return out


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
    t0 = time.perf_counter()
    cfg = config or RectifyConfig()
    if method not in METHODS:
        raise InputError(f"method: expected one of {list(METHODS)}, got {method!r}")
    rng = rng if rng is not None else np.random.default_rng(0)
    cap, ref, layout, corners, sheet_corners = _checked_inputs(captured, reference, layout,
                                                               corners, sheet_corners)
    st = _starting_estimate(cap, layout, corners, sheet_corners, method, cfg)
    initial = overlap_cost(cap, ref, st.H, cfg.objective, cfg.ink_stroke_px)
    if method == "dlt":
        out = _dlt_only(st)
    elif method == "ga":
        out = _refine_ga(cap, ref, layout, st, corners, cfg, rng)
    elif method == "edges" or (method == "auto" and st.source == "corners"):
        out = _refine_edges(cap, ref, layout, st, method == "auto", cfg)
    else:  # ecc, auto with marks
        out = _refine_content(cap, ref, layout, st, cfg)
    if out.initial is not None:
        initial = out.initial
    cost = overlap_cost(cap, ref, out.H, cfg.objective, cfg.ink_stroke_px)
    if method in ("ecc", "auto") and out.content not in ("marks", "edges"):
        cost = _keep_start_if_worse(out, cost, initial, st)
    H = out.H
    return Rectification(H=H / H[2, 2], method=out.how, cost=cost, initial_cost=initial,
                         seconds=time.perf_counter() - t0, converged=out.converged,
                         message=out.message, n_correspondences=out.n_corr,
                         residual_px=out.residual, confidence=out.confidence,
                         corner_sigma_px=out.sigma, ink_shift_px=out.shift)


def _keep_start_if_worse(out: _Outcome, cost: float, initial: float, st: _Start) -> float:
    """Content alignment that made the overlap worse than the start is not trusted: fall back
    to the start and say so (updates ``out``, returns the cost kept)."""
    if not (cost > initial and out.converged):
        return cost
    out.message = (f"ECC increased the objective ({initial:.0f} -> {cost:.0f}); kept the "
                   f"{st.source} estimate")
    out.converged, out.how, out.H, out.confidence = False, st.source, st.H.copy(), 0.0
    return initial
