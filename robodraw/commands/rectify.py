"""``robodraw rectify``: find the homography from a camera picture to the reference image."""

from __future__ import annotations

import argparse
from typing import Any


def _parse_corners(text: str, flag: str = "--corners"):
    import numpy as np

    from robodraw_core.errors import InputError

    try:
        vals = [float(v) for v in text.replace(";", ",").split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{flag}: expected 8 numbers x1,y1,...,x4,y4, got {text!r}") from None
    if len(vals) != 8:
        raise InputError(f"{flag}: expected 8 numbers x1,y1,...,x4,y4 (TL, TR, BR, BL), got {len(vals)}")
    return np.array(vals, float).reshape(4, 2)


def _read_image(path: str, what: str, color: bool):
    from pathlib import Path

    import cv2

    from robodraw_core.errors import InputError

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what} {p}: file not found")
    img = cv2.imread(str(p), cv2.IMREAD_COLOR if color else cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(f"{what} {p}: not a readable image (PNG, JPEG, TIFF, ...)")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB) if color else img


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("rectify", help="rectify a camera picture of the sheet into the reference frame",
                       description="Find H (captured px -> reference px) from the sheet's markers, "
                                   "else the sheet's edges near four rough corners (then a bounded "
                                   "ECC on the drawing), or the thesis's GA. Exits 1 with "
                                   "converged: false when the result cannot be trusted.")
    p.add_argument("captured", help="camera image of the executed sheet")
    p.add_argument("--reference", required=True, help="the original (target) image")
    p.add_argument("--corners", default=None,
                   help="x1,y1,...,x4,y4: where the reference's TL, TR, BR, BL corners appear "
                        "in the captured image, roughly (±20 px)")
    p.add_argument("--sheet-corners", default=None,
                   help="x1,y1,...,x4,y4: where the sheet's own TL, TR, BR, BL corners appear, "
                        "roughly (±20 px): what one clicks on a plain sheet")
    p.add_argument("--margin-mm", type=float, default=None,
                   help="paper around the drawing on every side (mm; default 25): where the "
                        "sheet's edges lie relative to the reference")
    p.add_argument("--sheet-margins-mm", default=None,
                   help="L,T,R,B: paper beyond the drawing on each side (mm), when the drawing is "
                        "not centred on the sheet (overrides --margin-mm for the sheet's edges)")
    p.add_argument("--profile", default=None,
                   help="hardware profile YAML: undistort the picture with its calibrated lens")
    p.add_argument("--method", default=None, choices=["auto", "dlt", "edges", "ecc", "ga"],
                   help="auto (default): markers when found, else the sheet's edges + bounded ECC "
                        "on the drawing; edges: edges alone; ecc: ECC on the content from the "
                        "markers or corners (no geometric check); ga: the thesis's GA")
    p.add_argument("--objective", default=None, choices=["symmetric", "thesis"],
                   help="cost reported and minimised by the GA: O_r + R_o (default) or O_r (Eqn 4.3)")
    p.add_argument("--px-per-mm", type=float, default=None,
                   help="reference resolution, for where the sheet's marks lie (default 1/0.3)")
    p.add_argument("--config", default=None, help="YAML file with a 'rectify' section")
    p.add_argument("--seed", type=int, default=0, help="seed of the GA's random generator")
    p.add_argument("--out", default=None, help="write the rectified image here")
    p.add_argument("--overlay", default=None,
                   help="write an overlay here: reference in blue, rectified execution in red")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _undistort(args: argparse.Namespace, captured: Any) -> tuple[Any, bool]:
    """The capture undistorted with ``--profile``'s calibrated lens (unchanged without one)."""
    from robodraw_core.errors import InputError

    if not args.profile:
        return captured, False
    from hardware.profile import load_profile
    from robodraw_env.vision.lens import lens_from_fields

    cam = load_profile(args.profile).camera
    lens = lens_from_fields(cam.camera_matrix, cam.dist_coeffs, cam.calibrated_size)
    if lens is None:
        raise InputError(f"--profile {args.profile}: camera.camera_matrix is empty (run "
                         f"'robodraw camera calibrate FRAMES/ --profile {args.profile}')")
    return lens.undistort(captured), True


def _layout(args: argparse.Namespace, shape: tuple[int, int]) -> Any:
    """The sheet's layout around a reference of ``shape`` (h, w), from the scale and margins."""
    from robodraw_core.errors import InputError
    from robodraw_env.vision.layout import SheetLayout

    if args.px_per_mm is not None and not args.px_per_mm > 0:
        raise InputError(f"--px-per-mm: expected a positive number, got {args.px_per_mm}")
    if args.margin_mm is not None and not args.margin_mm > 0:
        raise InputError(f"--margin-mm: expected a positive number, got {args.margin_mm}")
    h, w = shape
    extra: dict = {"margin_mm": args.margin_mm} if args.margin_mm is not None else {}
    if args.sheet_margins_mm:
        try:
            margins = tuple(float(v) for v in args.sheet_margins_mm.split(","))
        except ValueError:
            margins = ()
        if len(margins) != 4 or not all(m > 0 for m in margins):
            raise InputError(f"--sheet-margins-mm: expected 4 positive numbers L,T,R,B (mm), "
                             f"got {args.sheet_margins_mm!r}")
        extra["sheet_margins_mm"] = margins
    return SheetLayout((w, h), args.px_per_mm or 1 / 0.3, **extra)


def _write_overlay(path: str, reference: Any, rect: Any, stroke_px: Any) -> None:
    """Reference ink in blue, rectified execution in red, both black (BGR)."""
    import cv2
    import numpy as np

    from robodraw_core.errors import InputError
    from robodraw_env.vision.binarize import ink_mask
    from robodraw_env.vision.rectify import reference_ink

    ref = reference_ink(reference)
    ex = ink_mask(rect, stroke_px=stroke_px)
    over = np.full((*reference.shape, 3), 255, np.uint8)
    over[ref & ~ex] = (200, 80, 0)
    over[ex & ~ref] = (0, 0, 220)
    over[ex & ref] = (0, 0, 0)
    if not cv2.imwrite(path, over):
        raise InputError(f"--overlay {path}: could not write the image")


def _print_text(d: dict[str, Any], objective: str, undistorted: bool) -> None:
    print(f"method        {d['method']}{'  (undistorted first)' if undistorted else ''}")
    print(f"cost          {d['initial_cost']:.0f} -> {d['cost']:.0f} ({objective})")
    print(f"seconds       {d['seconds']:.3f}")
    print(f"residual      {d['residual_px']} px   confidence {d['confidence']:.2f}")
    print(f"converged     {d['converged']}  {d['message']}")
    print("H (captured -> reference):")
    for row in d["H"]:
        print("  " + "  ".join(f"{v: .6g}" for v in row))


def run(args: argparse.Namespace) -> int:
    import json
    from dataclasses import replace

    import cv2
    import numpy as np

    from robodraw_core.configio import load_config
    from robodraw_core.errors import InputError
    from robodraw_env.vision.rectify import RectifyConfig, rectify, warp_to_reference

    cfg = load_config(RectifyConfig, args.config, "rectify") if args.config else RectifyConfig()
    if args.objective:
        cfg = replace(cfg, objective=args.objective)
    method = args.method or cfg.method
    captured = _read_image(args.captured, "captured image", color=True)
    reference = _read_image(args.reference, "reference image", color=False)
    corners = _parse_corners(args.corners) if args.corners else None
    sheet_corners = _parse_corners(args.sheet_corners, "--sheet-corners") if args.sheet_corners else None
    layout = _layout(args, reference.shape)
    captured, undistorted = _undistort(args, captured)
    h, w = reference.shape
    res = rectify(captured, reference, layout, corners, method, cfg, np.random.default_rng(args.seed),
                  sheet_corners=sheet_corners)
    rect = warp_to_reference(captured, res.H, (h, w))
    if args.out and not cv2.imwrite(args.out, cv2.cvtColor(rect, cv2.COLOR_RGB2BGR)):
        raise InputError(f"--out {args.out}: could not write the image")
    if args.overlay:
        _write_overlay(args.overlay, reference, rect, cfg.ink_stroke_px)
    d = res.to_dict()
    d["undistorted"] = undistorted
    if args.json:
        print(json.dumps(d))
    else:
        _print_text(d, cfg.objective, undistorted)
    if not res.converged:
        import sys

        print(f"robodraw rectify: not trustworthy: {res.message}", file=sys.stderr)
        return 1
    return 0
