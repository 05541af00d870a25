"""Tune the ILC corrector on the validation split, and measure what the faithful task can reach.

Episodes run in worker processes (one per core), the same seeds for every setting. Nothing
here looks at the test split unless ``--split test`` is given (the report).

    python benchmarks/tune_ilc.py grid --episodes 16                  # choose on val
    python benchmarks/tune_ilc.py run --policy ilc --split test --episodes 40 --out F.json
    python benchmarks/tune_ilc.py run --policy ilc --set gain_lateral=0.4 --max-iterations 30 \
        --set gain_width=0.4 --split val --out bound.json              # the oracle bound

Each line of the output is a setting with success, median executions and the final figures
(``agents.evaluation.stats.summarize``); ``--out`` writes the episode records as well.
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import os
import subprocess
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _episode(job: tuple[str, str, dict[str, Any], dict[str, Any], int]) -> dict[str, Any]:
    import gymnasium as gym

    import robodraw_env  # noqa: F401
    from agents.evaluation.runner import run_episode
    from agents.policy import make_policy

    env_id, spec, policy_kw, env_kw, seed = job
    env = gym.make(env_id, **env_kw)
    try:
        pol = make_policy(spec, env)
        for k, v in policy_kw.items():
            if not hasattr(pol, k):
                raise SystemExit(f"--set {k}: {type(pol).__name__} has no such setting")
            setattr(pol, k, v)
        row = run_episode(env, pol, seed)
    finally:
        env.close()
    return row


def run_setting(env_id: str, spec: str, policy_kw: dict[str, Any], env_kw: dict[str, Any],
                seeds: list[int], pool: Any) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    from agents.evaluation.stats import summarize

    rows = pool.map(_episode, [(env_id, spec, policy_kw, env_kw, s) for s in seeds])
    summ = summarize(rows, spec)
    keep = ("success_rate", "median_iterations", "mean_iterations", "mean_final_f1",
            "mean_final_f1_tolerant", "mean_width_error", "mean_centreline_mean_mm",
            "mean_centreline_p95_mm", "mean_end_reached_fraction", "mean_end_over_mm",
            "mean_junction_fraction")
    brief = {k: summ[k] for k in keep} | {"ci": {k: summ["ci"].get(k) for k in keep}}
    return brief, rows


def _parse_sets(items: list[str] | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for it in items or []:
        k, _, v = it.partition("=")
        out[k] = json.loads(v)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=("grid", "run"))
    ap.add_argument("--env-id", default="robodraw/DrawFaithful-v0")
    ap.add_argument("--policy", default="ilc")
    ap.add_argument("--split", default="val")
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--seed", type=int, default=7000)
    ap.add_argument("--max-iterations", type=int, default=10)
    ap.add_argument("--set", action="append", help="policy setting NAME=JSON")
    ap.add_argument("--env-set", action="append", help="env setting NAME=JSON")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    env_kw = {"split": args.split, "max_iterations": args.max_iterations,
              **_parse_sets(args.env_set)}
    seeds = list(range(args.seed, args.seed + args.episodes))
    base = _parse_sets(args.set)
    if args.mode == "grid":
        grid = ({"junctions_width_ratio": [1.0, 1.1, 1.25], "junctions_gain_width": [0.7, 1.0]}
                if args.env_id != "robodraw/DrawFaithful-v0" else
                {"depth_scaled_offsets": [False, True], "k_rate": [0.5, 0.75]})
        settings = [base | dict(zip(grid, v)) for v in itertools.product(*grid.values())]
    else:
        settings = [base]
    results = []
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        for kw in settings:
            t0 = time.perf_counter()
            brief, rows = run_setting(args.env_id, args.policy, kw, env_kw, seeds, pool)
            line = {"policy": args.policy, "settings": kw, "env_id": args.env_id,
                    "env_kwargs": env_kw, "seeds": [seeds[0], seeds[-1]], **brief,
                    "seconds": round(time.perf_counter() - t0, 1)}
            print(json.dumps({k: v for k, v in line.items() if k != "ci"}), flush=True)
            results.append(line | {"episodes": rows})
    if args.out:
        doc = {"command": "python benchmarks/tune_ilc.py " + " ".join(
                   f"'{a}'" if " " in a else a for a in os.sys.argv[1:]),
               "commit": commit, "machine": {"cpus": os.cpu_count()}, "results": results}
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(doc, indent=1, default=str))


if __name__ == "__main__":
    main()
