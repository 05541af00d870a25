"""Tune the hand-made correctors on the validation split (drawings, brushes and papers).

Grid over the rule's steps (Δz, Δl) and the proportional corrector's gain and gap margin, on
``robodraw/DrawTrain-v0`` with ``split=val``, for both preliminary depths; the best setting
(success, then fewer executions, then F1) is written to ``configs/correctors.yaml``, which
``--policy rule-tuned`` / ``proportional-tuned`` read. Nothing here looks at the test split.

    python benchmarks/tune_correctors.py --episodes 30
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import gymnasium as gym
import yaml

import robodraw_env  # noqa: F401
from agents.evaluation.evaluate import evaluate
from agents.proportional import ProportionalPolicy
from agents.rule import RulePolicy

OUT = Path(__file__).resolve().parents[1] / "configs" / "correctors.yaml"


def score(r: dict) -> tuple:
    med = r["median_iterations"] if r["median_iterations"] is not None else 99.0
    return (round(r["success_rate"], 3), -med, round(r["mean_final_f1"], 3))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--seed", type=int, default=5000)
    args = ap.parse_args()
    grids = {
        "rule": (RulePolicy, {"dz_step_mm": [-0.3, -0.45, -0.6], "dl_step_px": [3.0, 4.5, 6.0]}),
        "proportional": (ProportionalPolicy, {"gain": [0.6, 0.8, 1.0],
                                              "gap_margin_px": [0.0, 1.0, 2.5]}),
    }
    best: dict[str, dict] = {}
    for z_start in ("fixed", "calibrated"):
        env = gym.make("robodraw/DrawTrain-v0", split="val", z_start=z_start)
        for name, (cls, grid) in grids.items():
            rows = []
            for values in itertools.product(*grid.values()):
                kw = dict(zip(grid.keys(), values))
                r = evaluate(env, cls.for_env(env, **kw), args.episodes, args.seed)
                rows.append((score(r), kw, r))
                print(z_start, name, kw, score(r), flush=True)
            rows.sort(key=lambda t: t[0], reverse=True)
            s, kw, r = rows[0]
            best.setdefault(name, {})[z_start] = {
                **kw, "val_success": r["success_rate"], "val_median_executions": r["median_iterations"],
                "val_mean_f1": round(r["mean_final_f1"], 4)}
        env.close()
    header = ("# Hand-made correctors' settings tuned on the validation split "
              "(benchmarks/tune_correctors.py;\n# DrawTrain-v0, split=val, "
              f"{args.episodes} episodes from seed {args.seed}), per preliminary depth.\n")
    OUT.write_text(header + yaml.safe_dump(best, sort_keys=True))
    print(json.dumps(best, indent=1))


if __name__ == "__main__":
    main()
