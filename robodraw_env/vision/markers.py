"""Automatic correspondences: ArUco markers and the robot's registration crosses (Fig 4.1b).

ArUco corners (sub-pixel refined) give a first homography with no clicking; the 8 crosses are
then found near where that homography predicts them, by matching an upright cross template in a
locally rectified patch, which makes the search independent of the camera's tilt.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from robodraw_core.errors import InputError
from robodraw_env.vision.binarize import to_gray
from robodraw_env.vision.dlt import apply_homography, dlt_homography
from robodraw_env.vision.layout import SheetLayout
from robodraw_env.vision.marks import aruco_dictionary


@dataclass
class Correspondences:
    """Matched points: ``captured`` (N, 2) camera px ↔ ``reference`` (N, 2) reference px."""

    captured: np.ndarray
    reference: np.ndarray
    aruco_ids: list[int] = field(default_factory=list)
    cross_ids: list[int] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.captured)

    def extend(self, cap: np.ndarray, ref: np.ndarray) -> None:
        self.captured = np.vstack([self.captured, np.reshape(cap, (-1, 2))])
        self.reference = np.vstack([self.reference, np.reshape(ref, (-1, 2))])


def empty() -> Correspondences:
    return Correspondences(np.zeros((0, 2)), np.zeros((0, 2)))


def detect_aruco(image: np.ndarray, layout: SheetLayout) -> Correspondences:
    """Corners of the layout's ArUco markers found in ``image`` (sub-pixel refined)."""
    out = empty()
    if not layout.use_aruco:
        return out
    gray = np.clip(to_gray(image), 0, 255).astype(np.uint8)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    params.cornerRefinementWinSize = 4
    params.cornerRefinementMaxIterations = 60
    params.cornerRefinementMinAccuracy = 0.005
    det = cv2.aruco.ArucoDetector(aruco_dictionary(layout.aruco_dictionary), params)
    corners, ids, _ = det.detectMarkers(gray)
    if ids is None:
        return out
    truth = layout.aruco_corners_px()
    seen: set[int] = set()
    for c, i in zip(corners, np.ravel(ids)):
        i = int(i)
        if i not in truth or i in seen:
            continue  # an id the layout does not print, or a duplicate (a false detection)
        seen.add(i)
        out.extend(np.asarray(c, float).reshape(4, 2), truth[i])
        out.aruco_ids.append(i)
    return out


def cross_template(layout: SheetLayout, pad: int) -> tuple[np.ndarray, float]:
    """Upright cross (ink = 1) in reference px with its centre at pixel ``(c, c)``, and ``c``."""
    arm = layout.cross_arm_mm * layout.px_per_mm
    half = layout.cross_width_mm * layout.px_per_mm / 2.0
    n = int(2 * np.ceil(arm + pad) + 1)
    c = (n - 1) / 2.0
    yy, xx = np.mgrid[0:n, 0:n].astype(np.float32) - c
    # antialiased: coverage of a bar of half-width `half`, length `arm` each way
    def bar(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (np.clip(half + 0.5 - np.abs(a), 0, 1) * np.clip(arm + 0.5 - np.abs(b), 0, 1))
    t = np.maximum(bar(yy, xx), bar(xx, yy))
    return t.astype(np.float32), c


def find_crosses(image: np.ndarray, layout: SheetLayout, H: np.ndarray,
                 search_px: float = 12.0, min_score: float = 0.6) -> Correspondences:
    """Centres of the registration crosses near where ``H`` (captured → reference) predicts them.

    For each cross, a patch around its reference position is rectified with ``H`` and an upright
    cross template is matched inside ±``search_px``; the peak is refined to sub-pixel by a
    parabola fit and mapped back into the camera image.
    """
    out = empty()
    if not layout.use_crosses:
        return out
    gray = to_gray(image)
    tmpl, c = cross_template(layout, pad=2)
    n = tmpl.shape[0]
    r = int(np.ceil(search_px))
    size = n + 2 * r
    Hinv = np.linalg.inv(H)
    for k, centre in enumerate(layout.cross_centres_px()):
        # patch pixel (u, v) <-> reference (centre - (size-1)/2 + (u, v))
        o = centre - (size - 1) / 2.0
        T = np.array([[1, 0, -o[0]], [0, 1, -o[1]], [0, 0, 1.0]]) @ H  # captured -> patch
        patch = cv2.warpPerspective(gray, T, (size, size), flags=cv2.INTER_LINEAR,
                                    borderMode=cv2.BORDER_REPLICATE)
        inv = patch.max() - patch  # ink bright
        res = cv2.matchTemplate(inv, tmpl, cv2.TM_CCOEFF_NORMED)
        _, score, _, (px, py) = cv2.minMaxLoc(res)
        if score < min_score:
            continue
        dx = dy = 0.0
        if 0 < px < res.shape[1] - 1:
            a, b, cc = res[py, px - 1], res[py, px], res[py, px + 1]
            den = a - 2 * b + cc
            dx = 0.5 * (a - cc) / den if den < 0 else 0.0
        if 0 < py < res.shape[0] - 1:
            a, b, cc = res[py - 1, px], res[py, px], res[py + 1, px]
            den = a - 2 * b + cc
            dy = 0.5 * (a - cc) / den if den < 0 else 0.0
        found_ref = o + np.array([px + dx + c, py + dy + c])
        cap = apply_homography(Hinv, found_ref[None])[0]
        out.extend(cap, centre)
        out.cross_ids.append(k)
    return out


def _fit_rejecting_outliers(corr: Correspondences, max_px: float = 2.0
                            ) -> tuple[np.ndarray | None, Correspondences]:
    """DLT, drop correspondences off by more than ``max_px`` (reference px), refit once."""
    try:
        H = dlt_homography(corr.captured, corr.reference)
    except InputError:
        return None, corr
    res = np.linalg.norm(apply_homography(H, corr.captured) - corr.reference, axis=1)
    keep = res <= max(max_px, 3.0 * float(np.median(res)))
    if keep.all():
        return H, corr
    n_aruco = len(corr.aruco_ids) * 4
    ids_a = [i for k, i in enumerate(corr.aruco_ids) if keep[4 * k:4 * k + 4].all()]
    ids_c = [i for k, i in enumerate(corr.cross_ids) if keep[n_aruco + k]]
    kept = Correspondences(corr.captured[keep], corr.reference[keep], ids_a, ids_c)
    try:
        return dlt_homography(kept.captured, kept.reference), kept
    except InputError:
        return None, kept


def marker_homography(image: np.ndarray, layout: SheetLayout,
                      H0: np.ndarray | None = None) -> tuple[np.ndarray | None, Correspondences, str]:
    """Homography (captured → reference) from ArUco corners and crosses; ``None`` if unreliable.

    ``H0`` is an optional rough estimate (e.g. from hand-picked corners) used to look for the
    crosses when fewer than 3 ArUco markers are visible (2 markers on one side of the sheet
    fix a homography badly). Correspondences that disagree with the fit by > 2 px are
    dropped; a fit that still leaves residuals > 1 px (median) is refused.
    Returns ``(H, correspondences, source)``.
    """
    corr = detect_aruco(image, layout)
    H = None
    source = ""
    wide = 25.0
    if len(corr.aruco_ids) >= 3:
        H = dlt_homography(corr.captured, corr.reference)
        source, wide = "markers", 10.0
    elif H0 is not None:
        H = np.asarray(H0, float)
    elif len(corr.aruco_ids) == 2:
        H = dlt_homography(corr.captured, corr.reference)  # rough: only to look for the crosses
    if H is None:
        return None, corr, ""
    allc = corr
    # two passes: a wide search from the rough estimate, then a tight one from the refined one
    for search in (wide, 4.0):
        crosses = find_crosses(image, layout, H, search_px=search)
        cand = Correspondences(np.vstack([corr.captured, crosses.captured]),
                               np.vstack([corr.reference, crosses.reference]),
                               list(corr.aruco_ids), list(crosses.cross_ids))
        if len(cand) < 4:
            break
        Hn, kept = _fit_rejecting_outliers(cand)
        if Hn is None:
            break
        H, allc = Hn, kept
        source = "markers" if kept.aruco_ids else "crosses"
    if not source:
        return None, corr, ""
    res = np.linalg.norm(apply_homography(H, allc.captured) - allc.reference, axis=1)
    if len(allc) < 4 or float(np.median(res)) > 1.0:
        return None, allc, ""
    return H, allc, source


def refine_crosses_ecc(image: np.ndarray, layout: SheetLayout, H: np.ndarray, passes: int = 2,
                       paper_px: float = 10.0, blur_sigma: float = 1.2,
                       exclude_inside: bool = True) -> tuple[np.ndarray, Correspondences, str]:
    """Sub-pixel cross centres by ECC (translation) in locally rectified patches, then DLT.

    Each cross is symmetric, so blur and line thickness cannot shift the estimate; only the
    8 crosses around the drawing are used (the centre one may be inked over). Each pass
    re-rectifies the patches with the newest H, so the local perspective left is negligible.
    Returns ``(H, correspondences, message)``; ``H`` is unchanged if too few crosses converge.
    """
    from robodraw_env.vision.binarize import reflectance

    corr = empty()
    if not layout.use_crosses:
        return H, corr, "no crosses in the layout"
    refl = reflectance(image, paper_px)
    tmpl, c = cross_template(layout, pad=4)
    tmpl = 1.0 - tmpl
    if blur_sigma > 0:
        tmpl = cv2.GaussianBlur(tmpl, (0, 0), blur_sigma)
    n = tmpl.shape[0]
    w, h = layout.image_size
    centres = layout.cross_centres_px()
    keep = [k for k, p in enumerate(centres)
            if not (exclude_inside and 0 <= p[0] <= w and 0 <= p[1] <= h)]
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-6)
    msg = ""
    for _ in range(passes):
        Hinv = np.linalg.inv(H)
        corr = empty()
        for k in keep:
            centre = centres[k]
            o = centre - c  # patch pixel (u, v) <-> reference o + (u, v)
            T = np.array([[1, 0, -o[0]], [0, 1, -o[1]], [0, 0, 1.0]]) @ H
            patch = cv2.warpPerspective(refl, T, (n, n), flags=cv2.INTER_LINEAR,
                                        borderMode=cv2.BORDER_REPLICATE)
            if float(patch.std()) < 1e-3:
                continue
            W = np.eye(2, 3, dtype=np.float32)
            try:
                _, W = cv2.findTransformECC(tmpl, patch, W, cv2.MOTION_TRANSLATION, crit, None, 1)
            except cv2.error:
                continue  # not a cross here (occluded, off the picture): leave it out
            t = W[:, 2].astype(float)
            if np.hypot(*t) > 3.0:
                continue  # jumped to something else
            found_ref = centre + t
            corr.extend(apply_homography(Hinv, found_ref[None])[0], centre)
            corr.cross_ids.append(k)
        if len(corr) < 4:
            msg = f"only {len(corr)} crosses refined; kept the previous estimate"
            return H, corr, msg
        try:
            H = dlt_homography(corr.captured, corr.reference)
        except InputError as exc:  # e.g. the 4 crosses left lie on one line
            return H, corr, f"refined crosses do not fix a homography ({exc}); kept the previous estimate"
    return H, corr, msg
