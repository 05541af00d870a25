"""``robodraw calibrate --fit-tuft``: the brush twin from one photographed calibration sheet.

From a photo (``--fit-tuft CAPTURE.png``), or drawn and photographed on the backend (the sim,
or the robot with ``--backend hardware``): rectify, refuse a photo that cannot be measured
(cut off, blurred, no ink; with the reason), measure, fit the tuft (CMA-ES), write the brush
YAML and, given a robot profile, point its ``twin_brush`` at it.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path
from typing import Any


def _executor(args: argparse.Namespace) -> Any:
    from robodraw_core.errors import InputError

    if args.backend == "hardware":
        if not args.hardware_profile:
            raise InputError("calibrate --backend hardware needs --hardware-profile PATH (the "
                             "robot's profile YAML; see configs/hardware/example.yaml)")
        from hardware.hardware_executor import HardwareExecutor
        from hardware.profile import load_profile

        return HardwareExecutor(load_profile(args.hardware_profile))
    from robodraw_env.sim import SimExecutor, load_sim_config

    return SimExecutor(load_sim_config(args.config))


def _twin_config(args: argparse.Namespace, executor: Any) -> Any:
    """The sim settings the twin is fitted with: the robot's (feed, sheet) given a profile,
    else the sim backend's."""
    if args.hardware_profile:
        from hardware.hardware_executor import twin_sim_config
        from hardware.profile import load_profile

        return twin_sim_config(load_profile(args.hardware_profile))
    if executor is not None:
        return executor.config
    from robodraw_env.sim import load_sim_config

    return load_sim_config(args.config)


def write_profile_twin(profile: Path, brush_yaml: Path) -> None:
    """Point the profile's ``twin_brush`` at ``brush_yaml``, keeping the rest of the file (and
    its comments) as it is."""
    text = profile.read_text()
    try:
        rel = brush_yaml.resolve().relative_to(profile.resolve().parent)
    except ValueError:
        rel = brush_yaml.resolve()
    line = f"twin_brush: {rel}   # robodraw calibrate --fit-tuft, {time.strftime('%Y-%m-%d')}"
    if re.search(r"(?m)^twin_brush:.*$", text):
        text = re.sub(r"(?m)^twin_brush:.*$", line, text)
    else:
        text = text.rstrip("\n") + "\n" + line + "\n"
    profile.write_text(text)


def run_fit_tuft(args: argparse.Namespace) -> int:
    import json

    import cv2
    import numpy as np

    from robodraw_core.errors import InputError
    from robodraw_env.sim.tuft_fit import fit_tuft, measure_capture
    from robodraw_env.sim.tuft_sheet import TuftSheet, sheet_plan

    sheet = TuftSheet()
    plan = sheet_plan(sheet)
    executor = _executor(args) if (args.backend == "hardware" or not args.fit_tuft) else None
    cfg = _twin_config(args, executor)
    from robodraw_env.sim.sim_executor import SimExecutor

    layout = SimExecutor(cfg).layout_for(plan)  # the sheet's marks as the profile lays them
    if args.sheet:
        from hardware.sheet import render_sheet
        from robodraw_env.sim.calibration import commanded_reference

        cv2.imwrite(args.sheet, render_sheet(layout, commanded_reference(plan)))
    t0 = time.perf_counter()
    source: str
    if args.fit_tuft:
        path = Path(args.fit_tuft)
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise InputError(f"{path}: not a readable image (the photo of the tuft sheet)")
        captured, H, source = cv2.cvtColor(img, cv2.COLOR_BGR2RGB), None, str(path)
        method = args.method if args.method != "oracle" else "dlt"
    else:
        rng = np.random.default_rng(args.seed)
        try:
            executor.reset(rng)
            ex = executor.execute(plan, rng)
        finally:
            executor.close()
        if ex.aborted:
            raise InputError(f"calibrate --fit-tuft: the sheet's execution was aborted: {ex.reason}")
        captured, layout, source = ex.captured, ex.layout, f"{args.backend} execution"
        method = args.method
        H = ex.H_true if method == "oracle" else None
        if method == "oracle" and H is None:
            raise InputError("--method oracle needs a backend that knows the true homography")
    meas, reasons, info = measure_capture(captured, layout, sheet, method, H)
    if meas is None:
        raise InputError("calibrate --fit-tuft: the photo of the tuft sheet is refused: "
                         + "; ".join(reasons))
    fit = fit_tuft(meas, sheet, cfg, budget=args.fit_budget, seed=args.seed)
    out = Path(args.out) if args.out else (
        Path(args.hardware_profile).with_suffix(".twin.yaml") if args.hardware_profile
        else Path("brush_twin.yaml"))
    fit.write_yaml(out, {"source": source, "rectification": info.get("rectification"),
                         "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())})
    if args.hardware_profile:
        write_profile_twin(Path(args.hardware_profile), out)
    doc = {"twin": str(out), **fit.to_dict(), "measured": meas.to_dict(),
           "seconds_total": round(time.perf_counter() - t0, 1)}
    if args.json:
        print(json.dumps(doc))
    else:
        print(f"brush twin fitted in {fit.seconds:.0f} s ({fit.evaluations} simulated sheets, "
              f"CMA-ES): {out}")
        for k, v in fit.to_dict()["errors_mm"].items():
            print(f"  fit error {k:<11} {v:.3f} mm (rms)")
        for k, v in fit.to_dict()["brush"].items():
            print(f"  {k:<18} {v}")
        if args.hardware_profile:
            print(f"profile {args.hardware_profile}: twin_brush set")
    return 0
