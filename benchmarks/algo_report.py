"""PPO against SAC and TQC on the same budget: one record from their training runs and a
``robodraw compare`` of the trained models on the same seeds.

    for a in ppo sac tqc; do
      robodraw train --algo $a --config configs/hyperparams/$a.yaml --env-id robodraw/DrawTrain-v0 \
          --timesteps 20000 --seed 0 --out runs/algos/$a
    done
    robodraw compare --policies ppo=runs/algos/ppo/best_model.zip,sac=runs/algos/sac/best_model.zip,\
tqc=runs/algos/tqc/best_model.zip,proportional-tuned --env-id robodraw/DrawTrain-v0 \
        --env-kwargs '{"split": "test"}' --episodes 60 --seed 9000 --out runs/algos/cmp
    python benchmarks/algo_report.py runs/algos/cmp/compare.json --runs runs/algos \
        --out docs/figures/algos_train_192.json

The record is the compare run's (summaries, and every policy's paired differences against the
others) with each algorithm's training record beside it: budget, seed, wall time, and the
validation curve its best model was chosen on.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.evaluation.compare_record import compare_record  # noqa: E402

TRAINING_KEYS = ("algo", "env_id", "timesteps", "seed", "hyperparams", "command", "obs_keys",
                 "env_kwargs", "wall_s", "machine", "validation")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("compare", type=Path)
    ap.add_argument("--runs", type=Path, required=True, help="folder of one run per algorithm")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    compare = json.loads(args.compare.read_text())
    names = [p["name"] for p in compare["policies"]]
    runs = {n: json.loads((args.runs / n / "model.json").read_text()) for n in names
            if (args.runs / n / "model.json").is_file()}
    budgets = sorted({m["timesteps"] for m in runs.values()})
    seeds = sorted({m["seed"] for m in runs.values()})
    others = [n for n in names if n not in runs]
    what = (f"{' and '.join(m['algo'] for m in runs.values())} (the same budget of "
            f"{' / '.join(str(b) for b in budgets)} env steps, seed {' / '.join(map(str, seeds))}) "
            f"on the {json.dumps(compare.get('env_kwargs'))} episodes of {compare.get('env_id')}"
            + (f", beside {', '.join(others)}" if others else ""))
    rec = compare_record(compare, what=what)
    rec["source"] = str(args.compare)
    rec["paired"] = []
    for name in names:  # every learned policy against every other policy
        if (args.runs / name).is_dir():
            rec["paired"].append({"policy": name,
                                  "against": compare_record(compare, name)["against"]})
    rec["training"] = {name: {k: m.get(k) for k in TRAINING_KEYS} for name, m in runs.items()}
    args.out.write_text(json.dumps(rec, indent=1))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
