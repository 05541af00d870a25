"""The brush twin's sim test (``agents.evaluation.twin_compare``) as a README record.

    python benchmarks/twin_report.py --env robodraw/Draw-v0 --policy proportional-tuned \\
        --z-start calibrated --episodes 40 --seed 9000 --workers 2 \\
        --out docs/figures/twin_test_580.json

Test split (drawings, brushes, papers), 580 px, the camera in the loop, the same seeds in
every condition (none, mean, fitted, true). ``robodraw figures`` renders the ``twin`` table.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    from agents.evaluation.twin_compare import CONDITIONS, twin_compare
    from robodraw_core.records import set_command

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="robodraw/Draw-v0")
    p.add_argument("--policy", default="proportional-tuned")
    p.add_argument("--z-start", default="calibrated", choices=("fixed", "calibrated"))
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--seed", type=int, default=9000)
    p.add_argument("--precompensate", type=int, default=5)
    p.add_argument("--max-iterations", type=int, default=10)
    p.add_argument("--conditions", default=",".join(CONDITIONS))
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    set_command(["python", "benchmarks/twin_report.py",
                 *(argv if argv is not None else sys.argv[1:])])
    kw = {"split": "test", "z_start": a.z_start, "max_iterations": a.max_iterations}
    rec = twin_compare(a.env, a.policy, range(a.seed, a.seed + a.episodes), a.precompensate,
                       a.conditions.split(","), kw, workers=a.workers,
                       progress=lambda s: print(s, flush=True))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(rec, indent=1, default=float))
    for c, s in rec["conditions"].items():
        print(c, {k: s[k] for k in ("first_accepted_rate", "median_real_executions",
                                     "mean_real_executions", "success_rate", "mean_final_f1")})
    if rec.get("fit"):
        print("fit", rec["fit"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
