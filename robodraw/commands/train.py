"""``robodraw train``: train a correction policy with Stable-Baselines3."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train a correction policy (needs robodraw[rl])")
    p.add_argument("--config", default=None, help="hyper-parameter YAML keyed by env id "
                   "(default: configs/hyperparams/ppo.yaml)")
    p.add_argument("--env-id", default="robodraw/DrawTrain-v0")
    p.add_argument("--algo", default="PPO")
    p.add_argument("--timesteps", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/train")
    p.add_argument("--vec", choices=("dummy", "subproc"), default="dummy",
                   help="subproc: one process per env (SubprocVecEnv, all cores)")
    p.add_argument("--resume", default=None, help="continue from a model or checkpoint .zip "
                   "(with this --seed; its record joins the new one's 'stages')")
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import shlex
    import sys

    from agents.learned.train import train
    from configs import CONFIG_DIR

    hp = args.config or CONFIG_DIR / "hyperparams" / f"{args.algo.lower()}.yaml"
    command = shlex.join(["robodraw", *sys.argv[1:]]) if sys.argv[1:2] == ["train"] else None
    path = train(args.env_id, args.out, hp, algo=args.algo, timesteps=args.timesteps,
                 seed=args.seed, vec=args.vec, resume=args.resume, progress=args.progress,
                 command=command)
    print(f"saved {path}")
    return 0
