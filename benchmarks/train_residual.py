"""Fit the learned residual on ILC (agents/learned/residual.py) by CMA-ES on the tuft.

    python benchmarks/train_residual.py --out agents/learned/models/residual_ilc.json \
        --generations 12 --popsize 8 --episodes 8 --workers 2

Every candidate of a generation runs the same train-split episodes of DrawFaithful-v0; the
fitted mean is then scored against ILC on the val split. The model file holds the weights
and the whole training record (agents/learned/residual_train.py).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learned.residual_train import ResidualTrainConfig, train_residual  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    d = ResidualTrainConfig()
    for name in ("generations", "popsize", "episodes", "val_episodes", "seed", "workers"):
        ap.add_argument("--" + name.replace("_", "-"), type=int, default=getattr(d, name))
    ap.add_argument("--sigma0", type=float, default=d.sigma0)
    ap.add_argument("--resume", default=None, help="start from this model's weights")
    args = ap.parse_args(argv)
    cfg = ResidualTrainConfig(generations=args.generations, popsize=args.popsize,
                              episodes=args.episodes, val_episodes=args.val_episodes,
                              seed=args.seed, workers=args.workers, sigma0=args.sigma0)
    cmd = "python benchmarks/train_residual.py " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    path = train_residual(cfg, args.out, command=cmd, log=lambda m: print(m, flush=True),
                          resume=args.resume)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
