"""``robodraw replicate``: thesis case 1 (§5.3) — the rule at Δz = −0.3 mm, Δl = 3 px, per execution."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replicate", help="thesis case 1: junctions connected per execution vs the thesis")
    p.add_argument("drawing", nargs="?", default="pavilion",
                   help="image path, bundled name (default: pavilion, the case-1 stand-in), or "
                        "synthetic:ID[:WIDTH_PX] for a generated drawing")
    p.add_argument("--seeds", type=int, default=8, help="episodes (seeds 0..N-1)")
    p.add_argument("--env-id", default="robodraw/Draw-v0")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from agents.evaluation.replicate import format_table, run_case, summarize, targets_met
    from robodraw.inputs import resolve_drawing
    from robodraw_core.errors import InputError

    if args.seeds < 1:
        raise InputError(f"--seeds must be >= 1, got {args.seeds}")
    if str(args.drawing).startswith("synthetic:"):
        from robodraw_env.corpus import SyntheticSpec, drawing_by_id

        parts = str(args.drawing).split(":")
        try:
            did = int(parts[1])
            width = int(parts[2]) if len(parts) > 2 else 5
        except (IndexError, ValueError):
            raise InputError(f"drawing: expected synthetic:ID[:WIDTH_PX], got {args.drawing!r}") from None
        drawing = drawing_by_id(did, SyntheticSpec(line_width_px=width))
    else:
        drawing = resolve_drawing(args.drawing)
    traces = run_case(drawing, list(range(args.seeds)), env_id=args.env_id)
    summary = summarize(traces)
    met = targets_met(summary)
    if args.json:
        print(json.dumps({"drawing": str(args.drawing), "summary": summary, "targets": met,
                          "episodes": [t.to_dict() for t in traces]}))
    else:
        print(format_table(summary, f"thesis case 1 on {args.drawing}, rule (-0.3 mm, 3 px), "
                                    f"{args.seeds} seeds; connected junction fraction"))
        print("  targets: " + ", ".join(f"{k} {'ok' if v else 'MISSED'}" for k, v in met.items()))
    return 0
