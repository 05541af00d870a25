"""Fit the simulated brush to the thesis's three case studies (agents/evaluation/case_fit.py).

    python benchmarks/fit_thesis_cases.py --speed-law px --budget 48 --out docs/fits/tuft_px.json

``--speed-law px`` also fits the robot's speed in drawing pixels per second (a robot that
streams the drawing's points at a fixed rate); ``mm`` keeps today's 20 mm/s on every drawing.
Seeds 100.. are used, so that ``robodraw replicate`` (seeds 0..7) reports on other brushes,
papers and camera poses than the fit saw. The record holds the best candidate, its per-case
outcome and residuals, the defaults' outcome on the same seeds, and every evaluation (JSONL).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def main() -> None:
    from agents.evaluation.case_fit import DATUM_PARAM, SPEED_PARAM, TUFT_PARAMS, evaluate, fit

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--speed-law", choices=("px", "mm"), default="px")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=int, default=48)
    ap.add_argument("--popsize", type=int, default=6)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--datum", action="store_true",
                    help="also fit how far below case 1's z = 0 the 'pressed more' z = 0 of "
                         "cases 2 and 3 lies")
    ap.add_argument("--junction-weight", type=float, default=4.0,
                    help="weight of the connected-junction trajectory in the objective")
    ap.add_argument("--start", type=json.loads, default=None,
                    help="JSON of starting values (default: the sim's defaults)")
    ap.add_argument("--sigma", type=float, default=0.25)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    seeds = list(range(100, 100 + a.seeds))
    params = (TUFT_PARAMS + ((SPEED_PARAM,) if a.speed_law == "px" else ())
              + ((DATUM_PARAM,) if a.datum else ()))
    before = evaluate({}, seeds, junction_weight=a.junction_weight)
    result = fit(seeds, params, budget=a.budget, popsize=a.popsize, workers=a.workers,
                 junction_weight=a.junction_weight, start=a.start, sigma0=a.sigma,
                 log_path=a.out.with_suffix(".jsonl"))
    result["defaults"] = before
    result["speed_law"] = a.speed_law
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(result, indent=1) + "\n")
    b = result["best"]
    print(f"defaults loss {before['loss']:.2f} -> best {b['loss']:.2f}: {b['values']}")
    for n, c in b["cases"].items():
        print(f"  case {n}: accepted at {c['accepted_at']}, z {c['z_at_acceptance']}, "
              f"loss {c['loss']}")


if __name__ == "__main__":
    main()
