"""``robodraw calibrate``: stroke width and end offset vs z (thesis Fig 4.14 and 5.3)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="measure stroke width and end offset vs z")
    p.add_argument("--backend", choices=("sim", "hardware"), default="sim")
    p.add_argument("--config", default=None, help="YAML with a 'sim' section (sim backend)")
    p.add_argument("--hardware-profile", "--profile", dest="hardware_profile", default=None,
                   metavar="PATH",
                   help="robot profile YAML for --backend hardware (see configs/hardware/example.yaml); "
                        "with --fit-tuft, the fitted twin is recorded in it (twin_brush)")
    p.add_argument("--z", default="", help="comma-separated z values in mm (default 0 … -2.4)")
    p.add_argument("--method", default="dlt",
                   help="rectification: a vision method (dlt = from the registration marks, "
                        "auto, ecc, ga) or oracle (the sim's true homography)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--plot", default="", help="write the width/offset plot here (PNG)")
    p.add_argument("--fit", action="store_true", help="also fit the brush model to the data")
    p.add_argument("--fit-surrogate", action="store_true",
                   help="sim: fit the fast engine's constants to the tuft (robodraw_env/sim/surrogate.py)")
    p.add_argument("--fit-tuft", nargs="?", const="", default=None, metavar="CAPTURE",
                   help="fit the brush twin (the tuft's parameters, CMA-ES) to the tuft "
                        "calibration sheet: from the photo CAPTURE, or (no CAPTURE) draw the "
                        "sheet on the backend, photograph and fit it")
    p.add_argument("--sheet", default="", metavar="PNG",
                   help="with --fit-tuft: write the tuft sheet to draw (as the robot draws it) here")
    p.add_argument("--out", default="", metavar="YAML",
                   help="with --fit-tuft: the fitted brush YAML (default: beside the profile as "
                        "PROFILE.twin.yaml, else brush_twin.yaml)")
    p.add_argument("--fit-budget", type=int, default=150,
                   help="with --fit-tuft: simulated sheets the fit may use (default 150)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _parse_z(text: str) -> tuple[float, ...]:
    from robodraw_core.errors import InputError

    try:
        vals = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise InputError(f"--z: expected comma-separated numbers (mm), got {text!r}") from None
    if not vals:
        raise InputError("--z: no values given")
    return vals


def run(args: argparse.Namespace) -> int:
    if args.fit_tuft is not None:
        from robodraw.commands.fit_tuft import run_fit_tuft

        return run_fit_tuft(args)
    return _run_curves(args)


def _run_curves(args: argparse.Namespace) -> int:
    import json
    import time

    import numpy as np

    from robodraw_core.errors import InputError
    from robodraw_env.sim.calibration import (
        DEFAULT_Z,
        CalibrationLayout,
        calibrate,
        plot_calibration,
    )

    if args.backend == "hardware":
        try:
            from hardware.hardware_executor import HardwareExecutor
            from hardware.profile import load_profile
        except ImportError:
            raise InputError("calibrate --backend hardware: the hardware package is not "
                             "installed in this build") from None
        if not args.hardware_profile:
            raise InputError("calibrate --backend hardware needs --hardware-profile PATH (the "
                             "robot's profile YAML; see configs/hardware/example.yaml)")
        executor = HardwareExecutor(load_profile(args.hardware_profile))
    else:
        from robodraw_env.sim import SimExecutor, load_sim_config

        executor = SimExecutor(load_sim_config(args.config))
    lay = CalibrationLayout(z_mm=_parse_z(args.z) if args.z else DEFAULT_Z)
    t0 = time.perf_counter()
    try:
        result = calibrate(executor, np.random.default_rng(args.seed), lay, method=args.method)
    finally:
        executor.close()
    out = result.to_dict()
    out["seconds"] = round(time.perf_counter() - t0, 3)
    if args.fit:
        from robodraw_env.sim.fit import fit_calibration

        out["fit"] = fit_calibration(result).to_dict()
    brush = None
    if args.backend == "sim":
        brush = executor.config.brush  # type: ignore[attr-defined]
        if args.fit_surrogate:
            from robodraw_env.sim.surrogate import fit_surrogate

            out["surrogate"] = fit_surrogate(brush).to_dict()
    if args.plot:
        plot_calibration(result, args.plot, brush=brush if brush is not None and
                         brush.engine == "tuft" else None)
        out["plot"] = args.plot
    if args.json:
        print(json.dumps(out))
    else:
        print(f"rectification: {out['rectification']}")
        print(f"{'z (mm)':>8} {'width (mm)':>11} {'end offset (mm)':>16}")
        for z, w, o in zip(out["z_mm"], out["width_mm"], out["end_offset_mm"]):
            print(f"{z:8.2f} {w:11.3f} {o:16.3f}")
        if "fit" in out:
            print("fit:", out["fit"])
        if "surrogate" in out:
            print("surrogate fitted to the tuft:", out["surrogate"])
    return 0
