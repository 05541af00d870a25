"""``robodraw plan``: images (or InkML/CSV recordings) → ordered drawing plans and exports."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan", help="extract and order the strokes of line drawings",
        description="Extract strokes (thesis ch. 3), order them, and write the plan, an SVG "
                    "preview and G-code. With several inputs, output paths get '-<stem>' "
                    "before their suffix (or replace '{stem}' where the path contains it).")
    p.add_argument("inputs", nargs="+", metavar="IMAGE", help="raster image, .inkml or .csv")
    p.add_argument("--out", help="write the plan as JSON (robodraw.plan/1)")
    p.add_argument("--svg", help="write an SVG preview")
    p.add_argument("--gcode", help="write 5-axis (X Y Z A B) G-code")
    p.add_argument("--order", choices=("preorder", "ce", "best"), default=None,
                   help="stroke order method (default: best for images; a tablet recording "
                        "keeps the writer's order)")
    p.add_argument("--reverse", dest="reverse", action=argparse.BooleanOptionalAction,
                   default=None, help="allow drawing a stroke reversed (default: on for images, "
                                      "off for tablet recordings; turn off for calligraphy)")
    p.add_argument("--config", help="planner YAML (default: the bundled configs/planner.yaml)")
    p.add_argument("--theta", type=float, help="override extract.theta_thre_deg (degrees)")
    p.add_argument("--pairing", choices=("rules", "learned"), default=None,
                   help="override extract.pairing: the thesis's angle rule, or the pairing "
                        "learned on characters (planners.pairing; better on calligraphy)")
    p.add_argument("--corners", choices=("rules", "learned"), default=None,
                   help="override extract.corners: the corner rules, or the corners learned on "
                        "characters (one written stroke turning or two meeting at a bend)")
    p.add_argument("--px-per-mm", type=float, help="override image.px_per_mm")
    p.add_argument("--seed", type=int, default=0, help="seed of the order solvers")
    p.add_argument("--json", action="store_true", help="one JSON object per input per line")
    p.set_defaults(func=run)


def output_path(template: str, stem: str, many: bool) -> str:
    from pathlib import Path

    if "{stem}" in template:
        return template.replace("{stem}", stem)
    if not many:
        return template
    t = Path(template)
    return str(t.with_name(f"{t.stem}-{stem}{t.suffix}"))


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import json
    import sys
    from pathlib import Path

    import numpy as np

    from planners.export_gcode import plan_to_gcode
    from planners.export_svg import plan_to_svg
    from planners.pipeline import plan_file, plan_summary
    from planners.settings import load_planner_config
    from robodraw_core.errors import ConfigError, RobodrawError

    cfg = load_planner_config(args.config)
    if args.theta is not None:
        if not 0 <= args.theta <= 180:
            raise ConfigError(f"--theta: expected degrees in [0, 180], got {args.theta}")
        cfg = dataclasses.replace(cfg, extract=dataclasses.replace(cfg.extract,
                                                                   theta_thre_deg=args.theta))
    if args.pairing is not None:
        cfg = dataclasses.replace(cfg, extract=dataclasses.replace(cfg.extract,
                                                                   pairing=args.pairing))
    if args.corners is not None:
        cfg = dataclasses.replace(cfg, extract=dataclasses.replace(cfg.extract,
                                                                   corners=args.corners))
    if args.px_per_mm is not None:
        if not args.px_per_mm > 0:
            raise ConfigError(f"--px-per-mm: expected a positive number, got {args.px_per_mm}")
        cfg = dataclasses.replace(cfg, image=dataclasses.replace(cfg.image,
                                                                 px_per_mm=args.px_per_mm))
    many = len(args.inputs) > 1
    failed = 0
    for path in args.inputs:
        try:
            res = plan_file(path, cfg, order=args.order, allow_reverse=args.reverse,
                            rng=np.random.default_rng(args.seed))
            stem = Path(path).stem
            written = []
            if args.out:
                o = output_path(args.out, stem, many)
                res.plan.save(o)
                written.append(o)
            if args.svg:
                o = output_path(args.svg, stem, many)
                Path(o).write_text(plan_to_svg(res.plan, res.drawing), encoding="utf-8")
                written.append(o)
            if args.gcode:
                o = output_path(args.gcode, stem, many)
                Path(o).write_text(plan_to_gcode(res.plan, cfg.gcode), encoding="utf-8")
                written.append(o)
        except RobodrawError as exc:
            print(f"robodraw plan: error: {exc}", file=sys.stderr)
            failed += 1
            continue
        except OSError as exc:
            print(f"robodraw plan: error: {path}: cannot write output: {exc}", file=sys.stderr)
            failed += 1
            continue
        for note in res.notes:
            print(f"robodraw plan: note: {note}", file=sys.stderr)
        if args.json:
            print(json.dumps(plan_summary(res)), flush=True)
        else:
            plan = res.plan
            nj = sum(j.kind == "junction" for j in plan.junctions)
            print(f"{path}: {len(plan.strokes)} strokes, {nj} junctions, pen-up "
                  f"{plan.pen_up_px():.0f} px = {plan.pen_up_px() / plan.px_per_mm:.1f} mm "
                  f"({plan.meta.get('order', {}).get('method', 'recorded order')}), "
                  f"{res.seconds * 1000:.0f} ms"
                  + (f"; wrote {', '.join(written)}" if written else ""))
    return 2 if failed else 0
