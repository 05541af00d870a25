"""``robodraw hardware check``: connect to the robot's controller and say what to fix; moves nothing."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("hardware", help="inspect the robot's motion controller (moves nothing)")
    hw = p.add_subparsers(dest="hardware_command", metavar="ACTION", required=True)
    c = hw.add_parser("check", help="firmware, axes, state, offsets and $$ limits against the profile")
    c.add_argument("--hardware-profile", required=True, metavar="PATH",
                   help="robot profile YAML (see configs/hardware/example.yaml)")
    c.add_argument("--port", default=None, help="override serial.port of the profile")
    c.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from dataclasses import replace

    from hardware.check import check_controller, format_report
    from hardware.profile import load_profile

    prof = load_profile(args.hardware_profile)
    if args.port:
        prof = replace(prof, serial=replace(prof.serial, port=args.port))
    rep = check_controller(prof)
    print(json.dumps(rep.to_dict()) if args.json else format_report(rep))
    return 0 if rep.ok else 1
