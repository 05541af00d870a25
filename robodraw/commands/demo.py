"""``robodraw demo``: the main job — the rule corrector on the bundled drawing, in simulation."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the whole loop with the rule policy on the bundled drawing")
    p.add_argument("--out", default="runs/demo", help="run directory (a fresh one if it is taken)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy", default="rule", help="rule | proportional | ilc | PATH.zip | RESIDUAL.json")
    p.add_argument("--env-id", default=None,
                   help="registered env id (default robodraw/Draw-v0, the thesis's task; "
                        "robodraw/DrawFaithful-v0: faithful acceptance, stroke-level corrections)")
    p.add_argument("--drawing", default=None,
                   help="a bundled drawing (pavilion, qinqing, tiger) or an image path")
    p.add_argument("--full-vision", action="store_true",
                   help="rectify with markers + refinement instead of the simulator's true homography")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def _fresh_dir(base: str) -> str:
    from pathlib import Path

    p = Path(base)
    k = 2
    while (p / "log.jsonl").exists():
        p = Path(f"{base}-{k}")
        k += 1
    return str(p)


def _write_preview(run_dir: str, drawing: object) -> str:
    """The preliminary scheme as an SVG (strokes by order, junction circles; thesis Fig 5.6)."""
    from pathlib import Path

    from planners.export_svg import plan_to_svg
    from planners.types import DrawingPlan

    plan = DrawingPlan.load(Path(run_dir) / "iter_01" / "plan.json")
    out = Path(run_dir) / "preview.svg"
    out.write_text(plan_to_svg(plan, drawing), encoding="utf-8")  # type: ignore[arg-type]
    return str(out)


def run(args: argparse.Namespace) -> int:
    import json
    import sys

    from agents.policy import make_policy
    from agents.run_log.loop import run_logged
    from robodraw.commands._env import make_env, print_progress
    from robodraw.inputs import resolve_drawing
    from robodraw_core.errors import ConfigError

    if args.env_id and args.full_vision:
        raise ConfigError("--full-vision and --env-id: give one (--full-vision is "
                          "--env-id robodraw/DrawFull-v0)")
    env_id = args.env_id or ("robodraw/DrawFull-v0" if args.full_vision else "robodraw/Draw-v0")
    ns = argparse.Namespace(backend="sim", config=None, seed=args.seed, max_iterations=None,
                            env_id=env_id)
    drawing = resolve_drawing(args.drawing)
    out = _fresh_dir(args.out)
    env = make_env(ns)
    try:
        policy = make_policy(args.policy, env)
        if not args.json:
            print(f"robodraw demo: {args.policy} policy on {drawing.source} "
                  f"({drawing.shape[1]}x{drawing.shape[0]} px, {drawing.size_mm[0]:.0f}x"
                  f"{drawing.size_mm[1]:.0f} mm), simulated brush", file=sys.stderr)
        command = ["robodraw", "demo", "--seed", str(args.seed), "--policy", args.policy,
                   *(["--drawing", args.drawing] if args.drawing else []),
                   *(["--full-vision"] if args.full_vision else []),
                   *(["--env-id", args.env_id] if args.env_id else []), "--out", args.out]
        summary = run_logged(env, policy, drawing, out, args.seed,
                             meta={"policy": args.policy, "env_id": ns.env_id, "backend": "sim",
                                   "command": command},
                             progress=None if args.json else print_progress)
    finally:
        env.close()
    summary["preview"] = _write_preview(summary["run_dir"], drawing)
    from agents.reports.run_page import report_or_warning

    summary["report"] = report_or_warning(summary["run_dir"])
    if args.json:
        print(json.dumps(summary))
    else:
        verdict = "accepted" if summary["terminated"] else f"not accepted ({summary['reason']})"
        fin = summary["final"]
        tol = (f", F1 within 0.3 mm {fin['f1_tolerant']:.3f}" if "f1_tolerant" in fin else "")
        print(f"{verdict} after {summary['iterations']} executions (final IoU {fin['iou']:.3f}, "
              f"F1 {fin['f1']:.3f}{tol}, junctions {fin['junctions_connected']}/"
              f"{fin['junctions_total']})")
        print(f"montage: {summary.get('montage')}")
        print(f"report (open in a browser): {summary['report']}")
        print(f"plan preview (stroke order, junctions): {summary['preview']}")
        print(f"progress plot: {summary.get('progress')}")
        print(f"run directory: {summary['run_dir']}")
    return 0
