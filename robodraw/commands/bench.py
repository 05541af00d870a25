"""``robodraw bench``: the benchmark suite, one JSON object of figures (medians, ratios)."""

from __future__ import annotations

import argparse

# "module:function" entries; each returns a dict of figures. Keep heavy imports inside them.
SUITES: tuple[str, ...] = (
    "planners.bench:run_benchmarks",
    "robodraw_env.vision.bench:run_benchmarks",
    "robodraw_env.sim.bench:run_benchmarks",
    "robodraw_env.bench:run_benchmarks",
    "planners.stroke_bench:run_benchmarks",
    "hardware.bench:run_benchmarks",
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run the benchmark suite")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--only", default="", help="comma-separated suite prefixes, e.g. planners,vision")
    p.add_argument("--quick", action="store_true", help="fewer repetitions (smoke check)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import importlib
    import json
    import sys

    only = [s.strip() for s in args.only.split(",") if s.strip()]
    results: dict[str, object] = {}
    for entry in SUITES:
        mod_name, fn_name = entry.split(":")
        if only and not any(o in mod_name for o in only):
            continue
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as exc:
            if exc.name == mod_name:
                continue  # suite not built yet
            raise
        print(f"[bench] {mod_name} ...", file=sys.stderr, flush=True)
        results.update(getattr(mod, fn_name)(quick=args.quick))
    if args.json:
        print(json.dumps(results))
    else:
        for k, v in results.items():
            print(f"{k:32s} {v}")
    return 0
