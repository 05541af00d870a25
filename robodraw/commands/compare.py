"""``robodraw compare``: several policies on the same seeded drawings and brushes, side by side."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="run several policies on the same seeded episodes; "
                       "write compare.json, a table and a quality-vs-executions plot")
    p.add_argument("--policies", default="rule,proportional",
                   help="comma-separated: rule | proportional | rule-tuned | proportional-tuned | ilc | "
                        "PATH.zip | RESIDUAL.json, each optionally NAME=… "
                        "(default: rule,proportional)")
    p.add_argument("--env-id", default="robodraw/Draw-v0", help="registered env id (variant)")
    p.add_argument("--env-kwargs", action="append", default=None, metavar="JSON",
                   help="keyword arguments for gymnasium.make, e.g. '{\"z_start\": \"calibrated\"}'; "
                        "given twice or more, every policy runs under each set (one entry per pair)")
    p.add_argument("--episodes", type=int, default=20, help="episodes per policy (seeds SEED…)")
    p.add_argument("--seed", type=int, default=0, help="seed of episode 0; episode k uses SEED+k")
    p.add_argument("--drawings", default=None, metavar="DIR|CORPUS",
                   help="a directory (or image) of drawings, cycled over the episodes, or a corpus "
                        "spec for the env (synthetic, kanji, bundled, …; default: the env's corpus)")
    p.add_argument("--max-iterations", type=int, default=None, help="executions per episode")
    p.add_argument("--config", default=None, help="env YAML (default: configs/env.yaml)")
    p.add_argument("--out", default="runs/compare",
                   help="directory for compare.json, compare.png and the final images")
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="fan episodes out over Ray: a local cluster (no ADDRESS), or ADDRESS "
                        "(e.g. ray://head:10001 or auto); needs robodraw[cluster]")
    p.add_argument("--ray-cpus", type=int, default=2, help="CPUs of the local Ray cluster")
    p.add_argument("--json", action="store_true", help="print the compare JSON")
    p.add_argument("--record", default=None, metavar="FILE",
                   help="also write the small record the README quotes (summaries with CIs, "
                        "what each statistic is, the command, commit and machine), e.g. "
                        "docs/figures/NAME.json")
    p.add_argument("--paired", default=None, metavar="POLICY",
                   help="with --record: this policy's paired differences against the others")
    p.add_argument("--what", default=None, help="with --record: one line saying what the run is")
    p.set_defaults(func=run)


def _variants(args: argparse.Namespace) -> list[dict[str, Any]]:
    """One env-kwargs dict per ``--env-kwargs``, with ``--max-iterations`` / ``--config``."""
    from agents.evaluation.compare import parse_env_kwargs
    from robodraw_core.errors import ConfigError

    variants = [parse_env_kwargs(t) for t in (args.env_kwargs or [None])]
    for kw in variants:
        if args.max_iterations is not None:
            if args.max_iterations < 1:
                raise ConfigError(f"--max-iterations: expected >= 1, got {args.max_iterations}")
            kw.setdefault("max_iterations", args.max_iterations)
        if args.config:
            kw.setdefault("config_path", args.config)
    return variants


def _probe(args: argparse.Namespace, policies: list[Any], variants: list[dict[str, Any]]
           ) -> Any:
    """Build every env and policy once before any work, so a bad option fails in one line;
    returns the drawings (None: the env's corpus). A ``--drawings`` corpus spec rewrites
    ``variants`` in place."""
    import json

    from agents.evaluation.compare import load_drawings, make_env
    from agents.policy import make_policy

    drawings = None
    for i, kw in enumerate(variants):
        probe = make_env(args.env_id, kw)
        try:
            if i == 0:
                drawings, _ = load_drawings(args.drawings, probe, kw)
            if drawings is None and args.drawings:  # a corpus spec: every variant draws from it
                _, variants[i] = load_drawings(args.drawings, probe, kw)
                probe.close()
                probe = make_env(args.env_id, variants[i], label=(
                    f"--drawings {args.drawings!r} (not a directory or image, so a corpus spec "
                    f"for the env) with --env-kwargs {json.dumps(kw)}"))
            for spec in policies:
                make_policy(spec.source, probe)
        finally:
            probe.close()
    return drawings


def _run_tasks(args: argparse.Namespace, tasks: list[Any]) -> list[dict[str, Any]]:
    """The episodes, in-process or on Ray (connected first: a cluster that is not there fails
    before the progress bar)."""
    import sys

    from tqdm import tqdm

    from agents.evaluation.compare import run_local

    ray, started = None, False
    if args.ray is not None:
        from agents.evaluation.fanout import init_ray

        ray, started = init_ray(args.ray, args.ray_cpus)
    bar = tqdm(total=len(tasks), desc="compare", unit="episode", file=sys.stderr)
    try:
        if ray is not None:
            from agents.evaluation.fanout import run_ray

            return run_ray(tasks, args.ray, num_cpus=args.ray_cpus, progress=bar.update)
        return run_local(tasks, progress=bar.update)
    finally:
        bar.close()
        if started:
            ray.shutdown()


def run(args: argparse.Namespace) -> int:
    import json
    import time

    from agents.evaluation.compare import (
        build_tasks,
        compare_document,
        parse_policies,
        plot,
        text_table,
        with_env_variants,
    )
    from robodraw_core.errors import ConfigError

    if args.episodes < 1:
        raise ConfigError(f"--episodes: expected >= 1, got {args.episodes}")
    policies = parse_policies(args.policies)
    if args.paired is not None and args.paired not in {p.name for p in policies}:
        raise ConfigError(f"--paired: expected one of --policies' names "
                          f"{sorted(p.name for p in policies)}, got {args.paired!r}")
    if args.paired is not None and not args.record:
        raise ConfigError("--paired goes with --record FILE (it is part of the record)")
    variants = _variants(args)
    drawings = _probe(args, policies, variants)
    entries = with_env_variants(policies, variants)
    tasks = build_tasks(entries, args.env_id, variants[0], args.episodes, args.seed, drawings)
    load_at_start = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t0 = time.perf_counter()
    rows = _run_tasks(args, tasks)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {
        "env_id": args.env_id,
        "env_kwargs": variants[0] if len(variants) == 1 else variants,
        "episodes": args.episodes,
        "seed": args.seed,
        "drawings": args.drawings,
        "run": {"runner": "ray" if args.ray is not None else "in-process",
                **({"ray_address": args.ray} if args.ray is not None else {}),
                "wall_s": round(time.perf_counter() - t0, 3), **_provenance(load_at_start)},
    }
    doc = compare_document(entries, rows, out, meta)
    (out / "compare.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    if args.record:
        from agents.evaluation.compare_record import compare_record

        try:
            rec = compare_record(doc, args.paired, args.what)
        except KeyError as exc:
            raise ConfigError(f"--paired: {exc.args[0]}") from None
        rec["source"] = str(out / "compare.json")
        Path(args.record).parent.mkdir(parents=True, exist_ok=True)
        Path(args.record).write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")
    plot(doc, out / "compare.png")
    if args.json:
        print(json.dumps(doc))
    else:
        print(text_table(doc))
        print(f"compare: {out / 'compare.json'}, {out / 'compare.png'} "
              f"(robodraw report {out / 'compare.json'} for the page)")
    return 0


def _provenance(load_at_start: float | None) -> dict[str, Any]:
    """How to redo this run: the command, the commit, the date and the machine (its load when
    the run started)."""
    from robodraw_core.records import provenance

    prov = provenance()
    prov["machine"]["load_average_at_start"] = (None if load_at_start is None
                                                else round(load_at_start, 2))
    return prov
