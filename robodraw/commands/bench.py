"""``robodraw bench``: the benchmark suites, each figure with its statistic, n, unit and, for
timings, its ratio to a CPU reference measured in the same run (``robodraw_core.records``)."""

from __future__ import annotations

import argparse
from typing import Any

from robodraw_core.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run the benchmark suites",
                       description="Run the benchmark suites. Timings carry across machines only "
                                   "as ratios: every timing comes with per_reference, its ratio "
                                   "to a fixed CPU workload timed in the same run.")
    p.add_argument("--json", action="store_true", help="print the whole record as one JSON object")
    p.add_argument("--only", default="", help="comma-separated suite names or prefixes, e.g. planners,vision")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (smoke check)")
    p.add_argument("--list", action="store_true", help="list the suites, what they measure and "
                                                       "their typical duration on this machine")
    p.add_argument("--jobs", type=int, default=1,
                   help="run the suites that measure no timings in this many parallel processes "
                        "(timing suites always run alone, after them)")
    p.add_argument("--runs", type=int, default=1, metavar="K",
                   help="run every timing suite K times: each figure is the median of the K "
                        "runs and its noise their spread (quality figures must agree)")
    p.add_argument("--record", default=None, metavar="DIR",
                   help="write one record per suite, DIR/bench_<suite>.json (the README's: docs/figures)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    from pathlib import Path

    from robodraw.bench_suites import SUITES, describe_suite, durations, run_suites, select

    if args.jobs < 1:
        raise InputError(f"--jobs: expected a positive number of processes, got {args.jobs}")
    if args.runs < 1:
        raise InputError(f"--runs: expected a positive number of runs, got {args.runs}")
    suites = select(args.only)
    if args.list:
        known = durations()
        for s in SUITES:
            d = known.get(s.name, {}).get("quick" if args.quick else "full")
            typ = f"~{d['wall_s']:.0f} s ({d['where']})" if d else "not run on this machine yet"
            kind = "timings" if s.timing else "no timings (may run in parallel)"
            print(f"{s.name:18s} {kind:34s} {typ}")
            print(f"{'':18s} {s.what}")
        return 0
    record = run_suites(suites, quick=args.quick, jobs=args.jobs, runs=args.runs,
                        progress=not args.no_progress and not args.json)
    if args.record:
        out = Path(args.record)
        out.mkdir(parents=True, exist_ok=True)
        for name in record["suites"]:
            path = out / f"bench_{name}.json"
            path.write_text(json.dumps(describe_suite(record, name), indent=1) + "\n", encoding="utf-8")
            print(f"[bench] record: {path}", file=sys.stderr)
    if args.json:
        print(json.dumps(record))
    else:
        _print_table(record)
    return 0


def _print_table(record: dict[str, Any]) -> None:
    ref = record["reference"]["reference_ms"]
    print(f"reference workload: {ref} ms ({record['machine']['cpu']}, {record['machine']['cores']} cores)")
    for name, suite in record["suites"].items():
        print(f"== {name} ({suite['wall_s']:.0f} s)")
        for key, fig in suite["figures"].items():
            if fig.get("info"):
                continue
            unit = f" {fig['unit']}" if fig.get("unit") else ""
            n = f", n={fig['n']} {fig['n_of']}" if fig.get("n") is not None else ""
            ratio = f"  [{fig['per_reference']} x ref]" if "per_reference" in fig else ""
            ratio += f"  (noise {fig['noise']:.0%} over {len(fig['runs'])} runs)" if "noise" in fig else ""
            print(f"{key:44s} {fig['value']}{unit}{ratio}  ({fig['statistic']}{n})")
