"""Rule vs proportional corrector on a generated evaluation set (the README's corrector table).

    python benchmarks/evaluate_correctors.py --episodes 50 --env-id robodraw/Draw-v0

Each episode draws a fresh synthetic line drawing (seeded: episode k uses seed + k), so
both policies see the same 50 drawings and the same simulated brushes and paper.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym

import robodraw_env  # noqa: F401
from agents.evaluation.evaluate import evaluate
from agents.policy import make_policy


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--env-id", default="robodraw/Draw-v0")
    ap.add_argument("--policies", default="rule,proportional")
    args = ap.parse_args()
    out = {}
    for name in args.policies.split(","):
        env = gym.make(args.env_id)
        t0 = time.perf_counter()
        res = evaluate(env, make_policy(name, env), args.episodes, seed=args.seed, progress=True,
                       policy_name=name)
        res["seconds"] = round(time.perf_counter() - t0, 1)
        out[name] = {k: v for k, v in res.items() if k != "per_episode"}
        out[name]["failures"] = [r for r in res["per_episode"] if not r["terminated"]][:10]
        env.close()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
