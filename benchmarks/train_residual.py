"""Fit a learned residual (agents/learned/residual.py) by CMA-ES on the tuft.

    python benchmarks/train_residual.py --out agents/learned/models/residual_ilc.json \
        --generations 12 --popsize 8 --episodes 8 --workers 2

Every candidate of a generation runs the same train-split episodes (default DrawFaithful-v0,
on ILC); the fitted mean is then scored against its base on the val split. On the thesis's
task, a residual on the slot model, both preliminary depths:

    python benchmarks/train_residual.py --out agents/learned/models/residual_slot.json \
        --env-id robodraw/Draw-v0 --base agents/learned/models/slot_ppo.zip \
        --heads depth,dl_gain --variants '[{"z_start": "fixed"}, {"z_start": "calibrated"}]' \
        --f1-weight 20

The model file holds the weights and the whole training record (agents/learned/residual_train.py).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learned.residual_train import ResidualTrainConfig, train_residual  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    d = ResidualTrainConfig()
    for name in ("generations", "popsize", "episodes", "val_episodes", "seed", "workers",
                 "exec_target"):
        ap.add_argument("--" + name.replace("_", "-"), type=int, default=getattr(d, name))
    for name in ("sigma0", "f1_weight", "fail_cost", "over_cost"):
        ap.add_argument("--" + name.replace("_", "-"), type=float, default=getattr(d, name))
    ap.add_argument("--env-id", default=d.env_id)
    ap.add_argument("--env-kwargs", type=json.loads, default=d.env_kwargs, help="JSON object")
    ap.add_argument("--val-env-kwargs", type=json.loads, default=d.val_env_kwargs,
                    help="JSON object")
    ap.add_argument("--variants", type=json.loads, default=[],
                    help="JSON list of env settings that episodes cycle through")
    ap.add_argument("--base", default=d.base, help="'ilc' or a saved slot model .zip")
    ap.add_argument("--heads", default=",".join(d.heads), help="comma-separated heads to fit")
    ap.add_argument("--fixed-point", action="store_true",
                    help="fit only features that vanish on the target (the base's fixed point stays)")
    ap.add_argument("--features", default="",
                    help="comma-separated head.feature to fit (default: every feature of --heads)")
    ap.add_argument("--resume", default=None, help="start from this model's weights")
    args = ap.parse_args(argv)
    cfg = ResidualTrainConfig(generations=args.generations, popsize=args.popsize,
                              episodes=args.episodes, val_episodes=args.val_episodes,
                              seed=args.seed, workers=args.workers, sigma0=args.sigma0,
                              f1_weight=args.f1_weight, fail_cost=args.fail_cost,
                              over_cost=args.over_cost, exec_target=args.exec_target,
                              env_id=args.env_id, env_kwargs=dict(args.env_kwargs),
                              val_env_kwargs=dict(args.val_env_kwargs),
                              variants=tuple(dict(v) for v in args.variants), base=args.base,
                              heads=tuple(h for h in args.heads.split(",") if h),
                              fixed_point=args.fixed_point,
                              features=tuple(f for f in args.features.split(",") if f))
    cmd = "python benchmarks/train_residual.py " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    path = train_residual(cfg, args.out, command=cmd, log=lambda m: print(m, flush=True),
                          resume=args.resume)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
