"""``robodraw run``: one logged episode of a policy on a drawing."""

from __future__ import annotations

import argparse

from robodraw.commands._env import add_env_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run the iterative loop on a drawing, logging every execution")
    p.add_argument("image", nargs="?", default=None,
                   help="target drawing: a path or a bundled name (default: pavilion)")
    p.add_argument("--policy", default="rule", help="rule | proportional | rule-tuned | proportional-tuned | ilc | PATH.zip | RESIDUAL.json")
    add_env_args(p)
    p.add_argument("--out", default="runs/run", help="run directory")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    from pathlib import Path

    from agents.policy import make_policy
    from agents.reports.run_page import report_or_warning
    from agents.run_log.loop import run_logged
    from robodraw.commands._env import make_env, print_progress
    from robodraw.inputs import resolve_drawing
    from robodraw_core.errors import InputError

    drawing = resolve_drawing(args.image)
    out = Path(args.out)
    if not args.resume and (out / "log.jsonl").exists():
        raise InputError(f"{out}: already holds a run; use --resume to continue it or another --out")
    env = make_env(args)
    command = ["robodraw", "run", *([args.image] if args.image else []), "--policy", args.policy,
               "--env-id", args.env_id, "--backend", args.backend, "--seed", str(args.seed), "--out", str(out)]
    for flag, value in (("--config", args.config), ("--max-iterations", args.max_iterations),
                        ("--hardware-profile", getattr(args, "hardware_profile", None)),
                        ("--precompensate", args.precompensate), ("--twin", args.twin)):
        command += [flag, str(value)] if value is not None else []
    try:
        policy = make_policy(args.policy, env)
        summary = run_logged(env, policy, drawing, out, args.seed,
                             meta={"policy": args.policy, "env_id": args.env_id, "backend": args.backend,
                                   "command": command},
                             resume=args.resume, progress=None if args.json else print_progress)
        last = env.unwrapped.last_execution
    finally:
        env.close()
    # a brush that could not be lifted on closing is the warning that matters most
    brush = str(getattr(env.unwrapped.executor, "close_warning", "") or "")
    summary["report"] = report_or_warning(out)
    reason = last.reason if last is not None and last.aborted else ""
    if reason:  # e.g. the robot stopped: say why, and fail the command
        summary["aborted"] = reason
    if args.json:
        print(json.dumps(summary))
    else:
        verdict = "accepted" if summary["terminated"] else f"not accepted ({summary['reason']})"
        twin = (f" (and {summary['twin_executions']} on the brush twin)"
                if "twin_executions" in summary else "")
        print(f"{verdict} after {summary['iterations']} executions{twin}; montage: "
              f"{summary.get('montage')}", file=sys.stdout)
        if summary.get("twin_refused"):
            print(f"brush twin refused, plain loop: {summary['twin_refused']}", file=sys.stdout)
        print(f"report: {summary['report']}")
    if reason:
        from robodraw.cli import EXIT_FAULT

        print(f"robodraw run: execution {summary['iterations']} aborted: {reason}"
              + (f"; {brush}" if brush else ""), file=sys.stderr)
        return EXIT_FAULT
    return 0
