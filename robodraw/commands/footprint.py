"""``robodraw footprint``: chapter 7 footprint characterisation from an under-glass video."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("footprint", help="measure brush footprints in a video or frame folder")
    p.add_argument("video", nargs="?", default="",
                   help="video file or folder of frames (with --simulate: where to write it)")
    p.add_argument("--simulate", choices=("spiral", "spring"), default=None,
                   help="first render the sim brush drawing this trajectory (thesis Result 1/2)")
    p.add_argument("--fps", type=float, default=25.0, help="frame rate of the video")
    p.add_argument("--px-per-mm", type=float, default=None,
                   help="scale of the under-glass camera (adds mm² figures)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--fit", action="store_true",
                   help="with --simulate: fit the brush model to the measured footprints")
    p.add_argument("--plot", default="", help="write the Fig 7.3–7.7 panels here (PNG)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import tempfile
    import time

    import numpy as np

    from robodraw_core.errors import InputError
    from robodraw_env.sim.footprint_video import (
        VideoSettings,
        characterize,
        plot_report,
        read_frames,
        render_video,
        spiral_trajectory,
        spring_trajectory,
        write_frames,
    )

    t0 = time.perf_counter()
    ppm = args.px_per_mm
    traj = None
    if args.simulate:
        from robodraw_env.sim.brush import BrushParams
        from robodraw_env.sim.config import BrushConfig

        traj = spiral_trajectory() if args.simulate == "spiral" else spring_trajectory()
        settings = VideoSettings(fps=args.fps, px_per_mm=ppm or VideoSettings().px_per_mm)
        ppm = settings.px_per_mm
        frames, _ = render_video(traj, BrushParams.from_config(BrushConfig()),
                                 np.random.default_rng(args.seed), settings)
        target = args.video or tempfile.mkdtemp(prefix="robodraw_footprint_")
        write_frames(frames, target, args.fps)
        args.video = target
    elif not args.video:
        raise InputError("footprint: give a VIDEO (file or frame folder) or --simulate")
    elif args.fit:
        raise InputError("footprint --fit needs the commanded trajectory: use it with --simulate")
    frames = read_frames(args.video)
    report = characterize(frames, fps=args.fps, px_per_mm=ppm)
    out = report.to_dict()
    out["video"] = str(args.video)
    if args.fit and traj is not None:
        from robodraw_env.sim.fit import fit_footprints

        out["fit"] = fit_footprints(report, traj, VideoSettings(fps=args.fps, px_per_mm=ppm)
                                    ).to_dict()
    out["seconds"] = round(time.perf_counter() - t0, 3)
    if args.plot:
        plot_report(report, args.plot)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out))
    else:
        area = [a for a in out["area"] if a]
        print(f"{out['video']}: {out['n_frames']} frames, footprint in {out['frames_touching']}")
        if area:
            print(f"area px: min {min(area):.0f}  median {np.median(area):.0f}  max {max(area):.0f}")
        print(f"would-be stroke (union) area: {out['union_area']} px")
        if "fit" in out:
            print("fit:", out["fit"])
    return 0
