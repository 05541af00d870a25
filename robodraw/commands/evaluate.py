"""``robodraw evaluate``: a policy's success rate, executions to acceptance and final IoU."""

from __future__ import annotations

import argparse

from robodraw.commands._env import add_env_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate", help="evaluate a policy over many seeded episodes")
    p.add_argument("--policy", default="rule", help="rule | proportional | rule-tuned | proportional-tuned | ilc | PATH.zip | RESIDUAL.json")
    p.add_argument("--drawings", default=None,
                   help="directory of drawings (default: the env's corpus, generated from the seed)")
    p.add_argument("--episodes", type=int, default=20)
    add_env_args(p)
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="fan episodes out over Ray: a local cluster (no ADDRESS), or ADDRESS "
                        "(e.g. ray://head:10001 or auto); the same JSON as without; needs "
                        "robodraw[cluster]")
    p.add_argument("--ray-cpus", type=int, default=2, help="CPUs of the local Ray cluster")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    from agents.evaluation.evaluate import evaluate
    from agents.policy import make_policy
    from robodraw.commands._env import make_env
    from robodraw_core.errors import ConfigError

    if args.episodes < 1:
        raise ConfigError(f"--episodes: expected >= 1, got {args.episodes}")
    drawings = None
    if args.drawings:
        from robodraw_env.corpus import FileCorpus

        fc = FileCorpus(args.drawings)
        from robodraw_env.corpus import load_image_drawing

        drawings = [load_image_drawing(f) for f in fc.files]
    if args.ray is not None and args.backend != "sim":
        raise ConfigError("--ray: only the simulator's episodes fan out (one robot draws one "
                          "episode at a time); drop --ray for --backend hardware")
    env = make_env(args)
    try:
        policy = make_policy(args.policy, env)
        if args.ray is None:
            result = evaluate(env, policy, args.episodes, seed=args.seed, drawings=drawings,
                              progress=True, policy_name=args.policy)
    finally:
        env.close()
    if args.ray is not None:
        result = _evaluate_on_ray(args, drawings)
    if args.json:
        print(json.dumps(result))
    else:
        ci = result["ci"]

        def band(name: str, d: int) -> str:
            c = ci.get(name)
            return f" [{c[0]:.{d}f}, {c[1]:.{d}f}]" if c else ""

        print(f"policy {result['policy']}: success {result['success_rate']:.0%} of {result['episodes']}"
              f"{band('success_rate', 2)}, median executions to acceptance "
              f"{result['median_iterations']}{band('median_iterations', 1)}, mean final IoU "
              f"{result['mean_final_iou']:.3f}{band('mean_final_iou', 3)}, F1 "
              f"{result['mean_final_f1']:.3f}{band('mean_final_f1', 3)}"
              + (f", F1 within 0.3 mm {result['mean_final_f1_tolerant']:.3f}"
                 f"{band('mean_final_f1_tolerant', 3)}"
                 if result.get("mean_final_f1_tolerant") is not None else "")
              + " (95 % CIs)")
    return 0


def _evaluate_on_ray(args: argparse.Namespace, drawings: list | None) -> dict:
    """The same episodes as :func:`agents.evaluation.evaluate.evaluate`, one Ray task each."""
    import sys

    from tqdm import tqdm

    from agents.evaluation.compare import PolicySpec, build_tasks
    from agents.evaluation.fanout import init_ray, run_ray
    from agents.evaluation.stats import summarize

    env_kwargs: dict = {}
    if args.config:
        env_kwargs["config_path"] = args.config
    if args.max_iterations is not None:
        env_kwargs["max_iterations"] = args.max_iterations
    named = [(f"drawing {k}", d) for k, d in enumerate(drawings)] if drawings else None
    tasks = build_tasks([PolicySpec(args.policy, args.policy)], args.env_id, env_kwargs,
                        args.episodes, args.seed, named, keep_image=False)
    ray, started = init_ray(args.ray, args.ray_cpus)
    try:
        with tqdm(total=len(tasks), desc=f"evaluate {args.policy}", unit="episode", file=sys.stderr) as bar:
            rows = run_ray(tasks, args.ray, num_cpus=args.ray_cpus, progress=bar.update)
    finally:
        if started:
            ray.shutdown()
    extra = ("policy", "index", "drawing", "drawing_source", "wall_s")  # not in evaluate's records
    return summarize([{k: v for k, v in r.items() if k not in extra} for r in rows], args.policy)
