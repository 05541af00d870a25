"""``robodraw replicate``: the thesis's case studies (§5.3) — the rule at each case's steps,
per execution, beside the thesis's numbers."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("replicate", help="the thesis's case studies: junctions, z and acceptance "
                                         "per execution vs the thesis")
    p.add_argument("drawing", nargs="?", default=None,
                   help="run the case's rule on this drawing instead of the case's own: an image "
                        "path, a bundled name, or synthetic:ID[:WIDTH_PX] for a generated drawing")
    p.add_argument("--case", default=None, choices=("1", "2", "3", "all"),
                   help="thesis case study (default 1; all = the three)")
    p.add_argument("--seeds", type=int, default=8, help="episodes (seeds 0..N-1)")
    p.add_argument("--max-iterations", type=int, default=10, help="executions per episode")
    p.add_argument("--env-id", default="robodraw/Draw-v0")
    p.add_argument("--plot", default=None, help="write the per-execution figure (PNG) here")
    p.add_argument("--unseen", action="store_true",
                   help="instead: the rule at the cases' steps on dense characters no fit saw, "
                        "small (like case 2) and large (like case 1)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--record", default=None, metavar="FILE",
                   help="also write the JSON with its provenance (command, commit, machine) and "
                        "what its statistics are, e.g. docs/figures/NAME.json")
    p.set_defaults(func=run)


def _drawing(arg: str):  # noqa: ANN202
    from robodraw.inputs import resolve_drawing
    from robodraw_core.errors import InputError

    if not arg.startswith("synthetic:"):
        return resolve_drawing(arg)
    from robodraw_env.corpus import SyntheticSpec, drawing_by_id

    parts = arg.split(":")
    try:
        did = int(parts[1])
        width = int(parts[2]) if len(parts) > 2 else 5
    except (IndexError, ValueError):
        raise InputError(f"drawing: expected synthetic:ID[:WIDTH_PX], got {arg!r}") from None
    return drawing_by_id(did, SyntheticSpec(line_width_px=width))


def run(args: argparse.Namespace) -> int:
    import json

    from agents.evaluation.replicate import (
        format_table,
        plot_cases,
        run_case,
        summarize,
        targets_met,
    )
    from agents.evaluation.thesis_cases import CASES
    from robodraw_core.errors import InputError

    if args.seeds < 1:
        raise InputError(f"--seeds must be >= 1, got {args.seeds}")
    if args.max_iterations < 1:
        raise InputError(f"--max-iterations must be >= 1, got {args.max_iterations}")
    if args.unseen:
        return _unseen(args)
    numbers = sorted(CASES) if args.case == "all" else [int(args.case or 1)]
    if args.drawing is not None and len(numbers) > 1:
        raise InputError("a drawing goes with one case's steps: give --case 1, 2 or 3")
    seeds = list(range(args.seeds))
    out, summaries = [], []
    for n in numbers:
        c = CASES[n]
        drawing = _drawing(args.drawing) if args.drawing is not None else c.load()
        traces = run_case(drawing, seeds, env_id=args.env_id, max_iterations=args.max_iterations,
                          dz_step_mm=c.dz_step_mm, dl_step_px=c.dl_step_px)
        summary = summarize(traces, n_exec=args.max_iterations, case=c)
        summaries.append(summary)
        met = targets_met(summary)
        name = args.drawing or c.drawing
        out.append({"case": n, "drawing": str(name), "summary": summary, "targets": met,
                    "steps": {"dz_mm": c.dz_step_mm, "dl_px": c.dl_step_px},
                    "episodes": [t.to_dict() for t in traces]})
        if not args.json:
            print(format_table(summary, f"thesis case {n} ({c.title}) on {name}, rule "
                                        f"({c.dz_step_mm:+.1f} mm, {c.dl_step_px:g} px), "
                                        f"{args.seeds} seeds; connected junction fraction"))
            print("  targets: " + ", ".join(f"{k} {'ok' if v else 'MISSED'}"
                                            for k, v in met.items()))
    if args.plot:
        plot_cases(summaries, args.plot)
    doc = out[0] if len(out) == 1 else {"cases": out}
    _record(args, doc, f"medians and ranges over {args.seeds} episodes (seeds 0..{args.seeds - 1}) "
                       f"per case; episodes hold every execution")
    if args.json:
        print(json.dumps(doc))
    return 0


def _record(args: argparse.Namespace, doc: dict, statistics: str) -> None:
    """``--record FILE``: the document with its provenance, the way every README record is."""
    import json
    from pathlib import Path

    from robodraw_core.records import provenance

    if not args.record:
        return
    rec = {"schema": "robodraw.replicate/1", **provenance(), "env_id": args.env_id,
           "seeds": args.seeds, "n_of": "episodes", "max_iterations": args.max_iterations,
           "statistics": statistics, **doc}
    Path(args.record).parent.mkdir(parents=True, exist_ok=True)
    Path(args.record).write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")


def _unseen(args: argparse.Namespace) -> int:
    import json

    from agents.evaluation.case_transfer import run_unseen

    r = run_unseen(seeds=list(range(args.seeds)), max_iterations=args.max_iterations)
    _record(args, r, f"per scale: accepted count and medians over its episodes "
                     f"({args.seeds} seeds per character)")
    if args.json:
        print(json.dumps(r))
        return 0
    print(f"the rule on {len(r['chars'])} dense characters no fit saw ({r['chars']}), "
          f"seeds 0..{args.seeds - 1}")
    for name, s in {**r["scales"], "overall": r["overall"]}.items():
        acc = "—" if s["accepted_median"] is None else f"{s['accepted_median']:g}"
        z = "—" if s["z_accepted_median"] is None else f"{s['z_accepted_median']:+.2f} mm"
        print(f"  {name:8s} accepted {s['accepted']}/{s['episodes']} "
              f"({s['accepted_fraction']:.0%}) within {args.max_iterations}; median at {acc}, "
              f"z {z}; connected per execution {s['connected_median']}")
    return 0
