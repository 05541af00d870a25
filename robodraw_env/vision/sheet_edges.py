"""The sheet's own boundary as the geometry of a plain sheet: edge points, robust lines, corners.

On paper without registration marks the drawing is a poor constraint on perspective (a small
character barely fixes it), while the four edges of the sheet are long, straight, high-contrast
and always in view. Near each rough corner we sample intensity profiles across every side, take
the sub-pixel position of the strongest step, fit one line per side robustly (Theil-Sen start,
then trimmed least squares), re-sample across the fitted lines, and intersect neighbouring lines
for the corners. The fit's residuals give each corner's standard deviation, which bounds how far
a later refinement on the ink may move it (``rectify``) and says when the edges are not to be
trusted (a side cut off by the view, occluded, or no contrast with the table).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

SIDES = ("top", "right", "bottom", "left")  # TL->TR, TR->BR, BR->BL, BL->TL
CORNERS = ("TL", "TR", "BR", "BL")


@dataclass(frozen=True)
class EdgeConfig:
    """Sheet-edge search settings (``configs/vision.yaml`` section ``rectify.edges``)."""

    search_px: float = field(default=45.0, metadata={"range": (3.0, 400.0)})  # first pass, ± across a side
    refine_px: float = field(default=6.0, metadata={"range": (1.0, 50.0)})  # second pass, ± the fitted line
    step_px: float = field(default=3.0, metadata={"range": (0.5, 50.0)})  # profile spacing along a side
    end_margin: float = field(default=0.07, metadata={"range": (0.0, 0.4)})  # side fraction skipped at each end
    min_contrast: float = field(default=5.0, metadata={"range": (0.0, 255.0)})  # grey levels per px at the step
    min_coverage: float = field(default=0.6, metadata={"range": (0.0, 1.0)})  # side length with inliers
    min_inlier_fraction: float = field(default=0.5, metadata={"range": (0.0, 1.0)})
    max_residual_px: float = field(default=0.6, metadata={"range": (0.01, 20.0)})  # RMS; more: bent or wrong edge
    max_corner_sigma_px: float = field(default=0.5, metadata={"range": (0.001, 20.0)})
    polarity: str = "auto"  # auto | dark_table (sheet brighter than what surrounds it) | light_table

    def __post_init__(self) -> None:
        from robodraw_core.errors import ConfigError

        if self.polarity not in ("auto", "dark_table", "light_table"):
            raise ConfigError(f"rectify.edges.polarity: expected auto, dark_table or light_table, "
                              f"got {self.polarity!r}")
        if self.refine_px > self.search_px:
            raise ConfigError(f"rectify.edges.refine_px ({self.refine_px}) must not exceed "
                              f"search_px ({self.search_px})")


@dataclass
class SideFit:
    """One side's line ``n·x = d`` (unit normal pointing away from the sheet) and its support."""

    normal: np.ndarray
    d: float
    points: np.ndarray  # (N, 2) inlier edge points
    residual_px: float  # RMS distance of the inliers to the line
    inlier_fraction: float
    coverage: float  # fraction of the side's length spanned by inliers
    n_profiles: int
    origin: np.ndarray = field(default_factory=lambda: np.zeros(2))  # for the offset variance
    direction: np.ndarray = field(default_factory=lambda: np.zeros(2))
    cov_ab: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.inf))  # offset a + b·t

    def offset_sigma(self, p: np.ndarray) -> float:
        """Standard deviation of the line's position across itself at point ``p``."""
        t = float((np.asarray(p) - self.origin) @ self.direction)
        v = np.array([1.0, t])
        return float(np.sqrt(max(v @ self.cov_ab @ v, 0.0)))


@dataclass
class EdgeFit:
    """The sheet's corners in the camera image (TL, TR, BR, BL), their uncertainty, the verdict."""

    corners: np.ndarray  # (4, 2) captured px
    corner_sigma_px: np.ndarray  # (4,)
    residual_px: float  # RMS over all sides' inliers
    sides: list[SideFit | None]
    ok: bool
    message: str = ""


def _sample(gray: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Bicubic samples of ``gray`` at float points of any leading shape (..., 2)."""
    shp = pts.shape[:-1]
    m = pts.reshape(-1, shp[-1] if len(shp) > 1 else 1, 2).astype(np.float32)  # rows < 32767
    out = cv2.remap(gray, m[..., 0], m[..., 1], cv2.INTER_CUBIC, borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(shp)


def _edge_points(gray: np.ndarray, p0: np.ndarray, p1: np.ndarray, half: float, cfg: EdgeConfig,
                 sign: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Sub-pixel step positions on profiles across the segment p0→p1.

    Returns (t along the side in px, offset along the outward normal in px, valid mask, sign).
    """
    L = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / max(L, 1e-9)
    n = np.array([u[1], -u[0]])  # outward for clockwise TL, TR, BR, BL (y down)
    m = cfg.end_margin * L
    t = np.arange(m, L - m + 1e-9, cfg.step_px)
    ds = 0.5
    s = np.arange(-half, half + 1e-9, ds)
    pts = p0[None, None] + t[:, None, None] * u[None, None] + s[None, :, None] * n[None, None]
    prof = _sample(gray, pts)
    prof = cv2.GaussianBlur(prof, (0, 0), sigmaX=1.0 / ds, sigmaY=1e-3)  # ~1 px along the profile
    der = np.gradient(prof, ds, axis=1)
    h, w = gray.shape
    inside = ((pts[..., 0] >= 1) & (pts[..., 0] <= w - 2) & (pts[..., 1] >= 1) & (pts[..., 1] <= h - 2))
    if sign is None:  # which way the step goes: inside brighter (a dark table) or darker
        amp_neg, amp_pos = np.where(inside, -der, 0).max(1), np.where(inside, der, 0).max(1)
        sign = -1.0 if np.median(amp_neg) >= np.median(amp_pos) else 1.0
    a = np.where(inside, sign * der, -np.inf)
    k = np.argmax(a, axis=1)
    rows = np.arange(len(t))
    peak = a[rows, k]
    valid = (k > 0) & (k < len(s) - 1) & (peak >= cfg.min_contrast)
    valid &= inside[rows, np.clip(k - 2, 0, len(s) - 1)] & inside[rows, np.clip(k + 2, 0, len(s) - 1)]
    kk = np.clip(k, 1, len(s) - 2)
    y0, y1, y2 = a[rows, kk - 1], a[rows, kk], a[rows, kk + 1]
    with np.errstate(divide="ignore", invalid="ignore"):  # -inf outside the picture
        den = y0 - 2 * y1 + y2
        frac = np.where(np.isfinite(den) & (den < 0), 0.5 * (y0 - y2) / den, 0.0)
    frac = np.clip(np.nan_to_num(frac), -0.5, 0.5)
    off = s[kk] + frac * ds
    return t, off, valid, sign


def _robust_line(t: np.ndarray, off: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """offset ≈ a + b·t: Theil-Sen start, then least squares on the points within 3 robust σ."""
    if len(t) < 4:
        return np.zeros(3), np.zeros(len(t), bool), np.inf
    i, j = np.triu_indices(len(t), 1)
    if len(i) > 20000:  # plenty for a median
        sel = np.linspace(0, len(i) - 1, 20000).astype(int)
        i, j = i[sel], j[sel]
    dt = t[j] - t[i]
    ok = np.abs(dt) > 1e-6
    b = float(np.median((off[j] - off[i])[ok] / dt[ok]))
    a = float(np.median(off - b * t))
    inl = np.ones(len(t), bool)
    for _ in range(4):
        r = off - (a + b * t)
        sig = 1.4826 * float(np.median(np.abs(r - np.median(r)))) + 1e-3
        inl = np.abs(r) <= max(3.0 * sig, 0.25)
        if inl.sum() < 4:
            break
        X = np.column_stack([np.ones(inl.sum()), t[inl]])
        (a, b), *_ = np.linalg.lstsq(X, off[inl], rcond=None)
    r = off[inl] - (a + b * t[inl])
    rms = float(np.sqrt(np.mean(r ** 2))) if inl.any() else np.inf
    return np.array([a, b, rms]), inl, rms


def _fit_side(gray: np.ndarray, p0: np.ndarray, p1: np.ndarray, half: float, cfg: EdgeConfig,
              sign: float | None) -> tuple[SideFit | None, float, str]:
    t, off, valid, sign = _edge_points(gray, p0, p1, half, cfg, sign)
    L = float(np.linalg.norm(p1 - p0))
    n_prof = len(t)
    if valid.sum() < 8:
        return None, sign, f"only {int(valid.sum())} of {n_prof} profiles found an edge"
    (a, b, rms), inl, _ = _robust_line(t[valid], off[valid])
    tv, ov = t[valid][inl], off[valid][inl]
    if len(tv) < 8:
        return None, sign, f"only {len(tv)} edge points agree on a line"
    u = (p1 - p0) / max(L, 1e-9)
    n = np.array([u[1], -u[0]])
    pts = p0[None] + tv[:, None] * u[None] + ov[:, None] * n[None]
    # the line through p0 + t·u + (a + b·t)·n, as n'·x = d with a unit normal n'
    q0 = p0 + a * n
    q1 = p0 + L * u + (a + b * L) * n
    dirn = (q1 - q0) / np.linalg.norm(q1 - q0)
    nn = np.array([dirn[1], -dirn[0]])
    X = np.column_stack([np.ones(len(tv)), tv])
    dof = max(len(tv) - 2, 1)
    res = ov - X @ np.array([a, b])
    s2 = float(np.sum(res ** 2) / dof)
    # neighbouring residuals of a wavy or curled edge are alike: fewer independent points than
    # profiles (AR(1) effective sample size), so the offset's variance is inflated accordingly
    rho = float(np.clip(np.corrcoef(res[:-1], res[1:])[0, 1], 0.0, 0.98)) if len(res) > 8 else 0.0
    cov = s2 * (1.0 + rho) / (1.0 - rho) * np.linalg.inv(X.T @ X)
    fit = SideFit(normal=nn, d=float(nn @ q0), points=pts, residual_px=float(rms),
                  inlier_fraction=float(len(tv) / n_prof), coverage=float((tv.max() - tv.min()) / L),
                  n_profiles=n_prof, origin=p0.copy(), direction=u.copy(), cov_ab=cov)
    return fit, sign, ""


def _intersect(a: SideFit, b: SideFit) -> tuple[np.ndarray, float]:
    """Where two side lines meet, and the sine of the angle between them."""
    A = np.array([a.normal, b.normal])
    det = float(np.linalg.det(A))
    if abs(det) < 1e-6:
        return np.full(2, np.nan), 0.0
    return np.linalg.solve(A, np.array([a.d, b.d])), abs(det)


def fit_sheet_edges(image: np.ndarray, rough_corners: np.ndarray, config: EdgeConfig | None = None
                    ) -> EdgeFit:
    """The sheet's corners (TL, TR, BR, BL) near ``rough_corners`` from its four straight edges.

    Two passes: profiles ±``search_px`` across the rough sides, then ±``refine_px`` across the
    fitted lines between the fitted corners (profiles then cross the edge at right angles).
    ``ok`` is false, with the reason, when a side is missing, short, noisy or bent.
    """
    from robodraw_env.vision.binarize import to_gray

    cfg = config or EdgeConfig()
    gray = np.ascontiguousarray(to_gray(image), np.float32)
    corners = np.asarray(rough_corners, float).reshape(4, 2)
    if _signed_area(corners) <= 0:
        return EdgeFit(corners, np.full(4, np.inf), np.inf, [None] * 4, False,
                       "the rough sheet corners are not in TL, TR, BR, BL (clockwise) order")
    sign: float | None = {"auto": None, "dark_table": -1.0, "light_table": 1.0}[cfg.polarity]
    sides: list[SideFit | None] = [None] * 4
    for half in (cfg.search_px, cfg.refine_px):
        new: list[SideFit | None] = []
        problems = []
        for i in range(4):
            fit, s_i, why = _fit_side(gray, corners[i], corners[(i + 1) % 4], half, cfg, sign)
            if cfg.polarity == "auto" and sign is None and fit is not None:
                sign = s_i  # one sheet, one table: all four sides step the same way
            new.append(fit)
            if fit is None:
                problems.append(f"{SIDES[i]} edge: {why}")
        sides = new
        if problems:
            return EdgeFit(corners, np.full(4, np.inf), np.inf, sides, False,
                           "sheet edges not found (" + "; ".join(problems) + ")")
        fitted, sig = _corners_from(sides)
        if not np.all(np.isfinite(fitted)):
            return EdgeFit(corners, np.full(4, np.inf), np.inf, sides, False,
                           "sheet edges found but two neighbouring sides are parallel")
        corners = fitted
    ok_sides = [s for s in sides if s is not None]
    res = float(np.sqrt(np.mean(np.concatenate([
        ((s.points @ s.normal) - s.d) ** 2 for s in ok_sides]))))
    problems = []
    for i, s in enumerate(ok_sides):
        if s.coverage < cfg.min_coverage:
            problems.append(f"the {SIDES[i]} edge is visible along only {100 * s.coverage:.0f}% of its "
                            f"length (the sheet may be cut off by the view or covered)")
        elif s.inlier_fraction < cfg.min_inlier_fraction:
            problems.append(f"only {100 * s.inlier_fraction:.0f}% of the {SIDES[i]} edge's profiles lie "
                            f"on one line (clutter or a torn edge)")
        elif s.residual_px > cfg.max_residual_px:
            problems.append(f"the {SIDES[i]} edge is not straight (RMS {s.residual_px:.2f} px > "
                            f"{cfg.max_residual_px} px: lens distortion not corrected, or a curled sheet)")
    h, w = gray.shape
    outside = [CORNERS[i] for i in range(4)
               if not (0 <= corners[i, 0] <= w - 1 and 0 <= corners[i, 1] <= h - 1)]
    if outside:
        problems.append(f"corner(s) {', '.join(outside)} lie outside the view (the sheet is cut off)")
    if float(np.max(sig)) > cfg.max_corner_sigma_px:
        problems.append(f"corner uncertainty {float(np.max(sig)):.2f} px > {cfg.max_corner_sigma_px} px")
    moved = np.linalg.norm(corners - np.asarray(rough_corners, float).reshape(4, 2), axis=1)
    if float(moved.max()) > cfg.search_px * 1.5:
        problems.append(f"a fitted corner lies {float(moved.max()):.0f} px from its rough position "
                        f"(> 1.5 × search_px {cfg.search_px}): another edge was found")
    return EdgeFit(corners, sig, res, sides, not problems, "; ".join(problems))


def _corners_from(sides: list[SideFit | None]) -> tuple[np.ndarray, np.ndarray]:
    """Corner i is where side i-1 meets side i; its σ from both lines' offset uncertainty."""
    pts = np.full((4, 2), np.nan)
    sig = np.full(4, np.inf)
    for i in range(4):
        a, b = sides[(i - 1) % 4], sides[i]
        if a is None or b is None:
            continue
        p, sin = _intersect(a, b)
        if sin < 0.05:
            continue
        pts[i] = p
        sig[i] = float(np.hypot(a.offset_sigma(p), b.offset_sigma(p)) / sin)
    return pts, sig


def _signed_area(q: np.ndarray) -> float:
    x, y = q[:, 0], q[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def find_sheet_quads(image: np.ndarray, min_area_frac: float = 0.15) -> list[np.ndarray]:
    """Candidate rough corners (TL, TR, BR, BL) of the sheet when nobody clicked them, the
    largest first (the caller keeps the first whose edges fit).

    The sheet is a bright region whose outline is a convex quadrilateral: grown from the
    view's centre, or the grey image thresholded at a few levels; each region's convex hull is
    simplified to four points and kept if the region fills it. Corners are named by position, so the
    sheet must appear upright (turned less than 45° in the view) — a fixed camera in front of
    the robot.
    """
    from robodraw_env.vision.binarize import to_gray

    g = np.clip(to_gray(image), 0, 255).astype(np.uint8)
    g = cv2.GaussianBlur(g, (0, 0), 2.0)
    h, w = g.shape
    found: list[tuple[float, np.ndarray]] = []
    otsu, _ = cv2.threshold(g, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    hi = float(np.percentile(g, 90))
    masks = []
    # 1. grow the sheet from the view's centre over the ink-free (median) image, neighbour to
    # neighbour: slow lighting changes pass, the step at the sheet's edge stops it
    med = cv2.medianBlur(g, 15)
    cy, cx = h // 2, w // 2
    win = med[cy - h // 8:cy + h // 8, cx - w // 8:cx + w // 8]
    sy, sx = np.unravel_index(int(np.argmax(win)), win.shape)
    for diff in (2, 3, 5):
        ff = np.zeros((h + 2, w + 2), np.uint8)
        cv2.floodFill(med.copy(), ff, (int(cx - w // 8 + sx), int(cy - h // 8 + sy)), 255, diff, diff,
                      4 | cv2.FLOODFILL_MASK_ONLY | (255 << 8))
        masks.append((ff[1:-1, 1:-1] > 0).astype(np.uint8))
    # 2. global levels: Otsu's and brighter (a light table merges with the sheet at a low one)
    masks += [(g > level).astype(np.uint8) for level in np.linspace(otsu, max(otsu, hi - 5), 6)]
    for bw in masks:
        bw = cv2.morphologyEx(bw, cv2.MORPH_OPEN, np.ones((7, 7), np.uint8))  # thin bridges
        contours, _ = cv2.findContours(bw, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not contours:
            continue
        c = max(contours, key=cv2.contourArea)
        area = cv2.contourArea(c)
        if not min_area_frac * h * w <= area <= 0.9 * h * w:
            continue  # too small, or the whole view (it leaked past the sheet's edge)
        hull = cv2.convexHull(c)
        peri = cv2.arcLength(hull, True)
        for eps in (0.01, 0.02, 0.03, 0.05):
            approx = cv2.approxPolyDP(hull, eps * peri, True)
            if len(approx) == 4:
                quad = approx.reshape(4, 2).astype(float)
                fill = area / max(abs(_signed_area(quad)), 1.0)  # 1: the region is the quad
                if fill >= 0.95:  # the region is (nearly) its quadrilateral
                    sm, df = quad.sum(1), quad[:, 0] - quad[:, 1]
                    q = np.array([quad[np.argmin(sm)], quad[np.argmax(df)], quad[np.argmax(sm)],
                                  quad[np.argmin(df)]])
                    if len({tuple(p) for p in q}) == 4 and _signed_area(q) > 0:
                        found.append((area, q))
                break
    found.sort(key=lambda t: -t[0])
    return [q for _, q in found]
