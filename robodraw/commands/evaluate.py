"""``robodraw evaluate``: a policy's success rate, executions to acceptance and final IoU."""

from __future__ import annotations

import argparse

from robodraw.commands._env import add_env_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="evaluate a policy over many seeded episodes")
    p.add_argument("--policy", default="rule", help="rule | proportional | PATH.zip")
    p.add_argument("--drawings", default=None,
                   help="directory of drawings (default: the env's corpus, generated from the seed)")
    p.add_argument("--episodes", type=int, default=20)
    add_env_args(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from agents.evaluate import evaluate
    from agents.policy import make_policy
    from planners.errors import ConfigError
    from robodraw.commands._env import make_env

    if args.episodes < 1:
        raise ConfigError(f"--episodes: expected >= 1, got {args.episodes}")
    drawings = None
    if args.drawings:
        from robodraw_env.corpus import FileCorpus

        fc = FileCorpus(args.drawings)
        from robodraw_env.corpus import load_image_drawing

        drawings = [load_image_drawing(f) for f in fc.files]
    env = make_env(args)
    try:
        policy = make_policy(args.policy, env)
        result = evaluate(env, policy, args.episodes, seed=args.seed, drawings=drawings,
                          progress=True, policy_name=args.policy)
    finally:
        env.close()
    if args.json:
        print(json.dumps(result))
    else:
        print(f"policy {result['policy']}: success {result['success_rate']:.0%} of {result['episodes']}, "
              f"median executions to acceptance {result['median_iterations']}, "
              f"mean final IoU {result['mean_final_iou']:.3f}")
    return 0
