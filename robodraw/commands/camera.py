"""``robodraw camera``: the lens — print a ChArUco board, calibrate from pictures of it.

``robodraw camera board --out board.png`` writes the board to print; ``robodraw camera
calibrate FRAMES/ --board charuco --profile robot.yaml`` finds the board's corners in every
picture of FRAMES/, fits intrinsics and distortion, and writes them into the hardware
profile's ``camera`` section (``camera_matrix``, ``dist_coeffs``, ``calibrated_size``), from
where captures are undistorted before rectification.
"""

from __future__ import annotations

import argparse


def _board_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--board", default="charuco", choices=["charuco"], help="calibration target")
    p.add_argument("--squares", default="7x5", help="chessboard squares, X x Y (default 7x5)")
    p.add_argument("--square-mm", type=float, default=30.0, help="side of one square (mm, as printed)")
    p.add_argument("--marker-mm", type=float, default=22.0, help="side of one marker (mm, as printed)")
    p.add_argument("--dictionary", default="DICT_5X5_100", help="ArUco dictionary of the markers")
    p.add_argument("--legacy", action="store_true",
                   help="a board from OpenCV < 4.6 or calib.io with an even number of rows")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("camera", help="calibrate the camera's lens (ChArUco) into the hardware profile",
                       description="Lens calibration: print a ChArUco board, photograph it 10-20 "
                                   "times at different tilts and positions, calibrate.")
    csub = p.add_subparsers(dest="camera_command", required=True, metavar="{board,calibrate}")
    b = csub.add_parser("board", help="write the ChArUco board as an image to print")
    _board_args(b)
    b.add_argument("--out", required=True, help="PNG to write")
    b.add_argument("--dpi", type=float, default=300.0, help="print resolution (px per inch)")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=run)
    c = csub.add_parser("calibrate", help="fit intrinsics and distortion from pictures of the board")
    c.add_argument("frames", help="folder of pictures of the board (PNG, JPEG, ...)")
    _board_args(c)
    c.add_argument("--profile", default=None,
                   help="hardware profile YAML to write the lens into (created if missing)")
    c.add_argument("--model", default="k1k2", choices=["k1k2", "full"],
                   help="k1k2 (default): k1, k2, p1, p2; full: k3 too (needs many wide views)")
    c.add_argument("--min-corners", type=int, default=8, help="skip pictures with fewer corners")
    c.add_argument("--max-rms", type=float, default=1.0,
                   help="refuse (exit 1, profile untouched) when the reprojection RMS exceeds this (px)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.set_defaults(func=run)


def _spec(args: argparse.Namespace):
    from robodraw_core.errors import InputError
    from robodraw_env.vision.lens import CharucoSpec

    try:
        sx, sy = (int(v) for v in args.squares.lower().split("x"))
    except ValueError:
        raise InputError(f"--squares: expected X x Y, e.g. 7x5, got {args.squares!r}") from None
    for name in ("square_mm", "marker_mm"):
        if not getattr(args, name) > 0:
            raise InputError(f"--{name.replace('_', '-')}: expected a positive number, got {getattr(args, name)}")
    return CharucoSpec((sx, sy), args.square_mm, args.marker_mm, args.dictionary, args.legacy)


def _write_profile(path: str, fields: dict) -> None:
    """Set the lens fields in the profile's camera section, keeping the rest; validate it."""
    from pathlib import Path

    import yaml

    from hardware.profile import load_profile
    from robodraw_core.errors import InputError

    p = Path(path)
    data: dict = {}
    if p.exists():
        loaded = yaml.safe_load(p.read_text()) or {}
        if not isinstance(loaded, dict):
            raise InputError(f"--profile {p}: expected a YAML mapping, got {type(loaded).__name__}")
        data = loaded
    cam = data.get("camera") or {}
    if not isinstance(cam, dict):
        raise InputError(f"--profile {p}: 'camera' must be a mapping")
    cam.update(fields)
    data["camera"] = cam
    text = yaml.safe_dump(data, sort_keys=False)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(text)
    try:
        load_profile(tmp)  # the whole profile must still load (ranges, types) before replacing it
    except Exception:
        tmp.unlink(missing_ok=True)
        raise
    tmp.replace(p)


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    from pathlib import Path

    import cv2

    from robodraw_core.errors import InputError

    spec = _spec(args)
    if args.camera_command == "board":
        sx, sy = spec.squares
        ppmm = args.dpi / 25.4
        w = int(round(sx * spec.square_mm * ppmm))
        h = int(round(sy * spec.square_mm * ppmm))
        margin = int(round(10 * ppmm))
        img = spec.board().generateImage((w + 2 * margin, h + 2 * margin), marginSize=margin)
        if not cv2.imwrite(args.out, img):
            raise InputError(f"--out {args.out}: could not write the image")
        d = {"out": args.out, "size_px": [int(img.shape[1]), int(img.shape[0])], "dpi": args.dpi,
             "board_mm": [sx * spec.square_mm, sy * spec.square_mm]}
        print(json.dumps(d) if args.json else
              f"wrote {args.out} ({img.shape[1]}x{img.shape[0]} px); print at {args.dpi:g} dpi, "
              f"no scaling: squares must measure {spec.square_mm:g} mm")
        return 0

    from hardware.capture import IMAGE_SUFFIXES
    from robodraw_env.vision.lens import calibrate_charuco

    folder = Path(args.frames)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a directory of board pictures")
    files = sorted(f for f in folder.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise InputError(f"{folder}: no images ({', '.join(IMAGE_SUFFIXES)})")
    frames = []
    for f in files:
        img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        if img is None:
            raise InputError(f"{f}: not a readable image")
        frames.append((f.name, img))
    cal = calibrate_charuco(frames, spec, min_corners=args.min_corners, model=args.model)
    d = cal.to_dict()
    ok = cal.rms_px <= args.max_rms
    d["accepted"] = ok
    if ok and args.profile:
        _write_profile(args.profile, cal.lens.to_profile_fields())
        d["profile"] = args.profile
    if args.json:
        print(json.dumps(d))
    else:
        K = cal.lens.K
        print(f"frames        {len(cal.frames_used)} used, {len(cal.frames_rejected)} skipped")
        for name, why in cal.frames_rejected.items():
            print(f"  skipped {name}: {why}")
        print(f"rms           {cal.rms_px:.3f} px")
        print(f"focal         fx {K[0, 0]:.2f}  fy {K[1, 1]:.2f} px; centre ({K[0, 2]:.1f}, {K[1, 2]:.1f})")
        print("distortion    " + "  ".join(f"{v:.5g}" for v in cal.lens.dist))
        if ok and args.profile:
            print(f"wrote         {args.profile} (camera.camera_matrix, dist_coeffs, calibrated_size)")
    if not ok:
        print(f"robodraw camera calibrate: reprojection RMS {cal.rms_px:.3f} px > --max-rms "
              f"{args.max_rms} px: not written (blurred or moving pictures, a wrong --square-mm/"
              f"--marker-mm, or a board printed scaled)", file=sys.stderr)
        return 1
    return 0
