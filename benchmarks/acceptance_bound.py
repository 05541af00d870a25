"""Can an episode be accepted at all with the thesis's levers? A search per seed.

The sim is deterministic for a seed, so "no corrector accepted seed s" can be put to the test:
run a grid of proportional correctors — target width ratios from thin to twice the target,
elongation margins and minimum steps from the shipped ones to five times larger, deeper
fallbacks for broken strokes — on each seed, with the whole iteration budget. A seed one of
them accepts is acceptable with junction-level actions; one none accepts is counted as
unreachable by this search (a lower bound on what is acceptable, not a proof)::

    python benchmarks/acceptance_bound.py --env-id robodraw/Draw-v0 \
        --env-kwargs '{"split": "test"}' --seeds 9004 9054 --out docs/figures/acceptance_bound_test_580.json
"""

from __future__ import annotations

import argparse
import itertools
import json
import shlex
import sys
from pathlib import Path

from agents.evaluation.compare import make_env
from agents.evaluation.runner import run_episode
from agents.proportional import ProportionalPolicy

GRID = {"target_width_ratio": (0.9, 1.1, 1.4, 1.8, 2.2),
        "gap_margin_px": (1.0, 4.0, 10.0),
        "min_dl_px": (2.0, 8.0),
        "broken_dz_mm": (-0.4, -1.0)}


def search(env_id: str, env_kwargs: dict, seed: int) -> dict:
    """The first grid setting that gets ``seed`` accepted (or none), and how many were tried."""
    env = make_env(env_id, env_kwargs)
    tried = 0
    best = None
    for values in itertools.product(*GRID.values()):
        kw = dict(zip(GRID, values))
        tried += 1
        row = run_episode(env, ProportionalPolicy.for_env(env, **kw), seed)
        if best is None or (row.get("final_f1") or 0) > (best[1].get("final_f1") or 0):
            best = (kw, row)
        if row.get("success"):
            env.close()
            return {"seed": seed, "accepted": True, "settings": kw, "tried": tried,
                    "iterations": row.get("iterations")}
    env.close()
    return {"seed": seed, "accepted": False, "tried": tried,
            "best_f1_settings": best[0] if best else None,
            "best_final_reasons": best[1].get("final_reasons") if best else None}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env-id", default="robodraw/Draw-v0")
    ap.add_argument("--env-kwargs", default="{}")
    ap.add_argument("--seeds", type=int, nargs="+", required=True)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    kw = json.loads(args.env_kwargs)
    rows = [search(args.env_id, kw, s) for s in args.seeds]
    for r in rows:
        print(json.dumps(r))
    rec = {"env_id": args.env_id, "env_kwargs": kw, "grid": GRID, "seeds": rows,
           "command": shlex.join(["python", "benchmarks/acceptance_bound.py", *sys.argv[1:]])}
    if args.out:
        args.out.write_text(json.dumps(rec, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
