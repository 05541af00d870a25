"""Scan fixed gains on a slot model's Δl — at junctions and at free ends — on whole episodes.

    python benchmarks/residual_gain_scan.py --out runs/gain_scan --split train --seed 1000 \
        --episodes 30 --junction 0.6,0.8,1.0 --free 0.6,0.8,1.0

Why: before fitting a residual's weights it pays to see where the F1 and the executions move.
Each grid point is a residual file (``agents/learned/residual.py``, head ``dl_gain``: bias and
free-end weight set so that the gain is exactly the one asked for, nothing fitted) on the
base model; all of them and the base run the same episodes through ``robodraw compare``, once
per start (z = 0 and calibrated), each run writing its ``--record`` next to the grid files.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learned.residual import HEADS, to_json  # noqa: E402

STARTS = {"z0": {}, "calibrated": {"z_start": "calibrated"}}


def gain_weights(junction: float, free: float) -> list[float]:
    """``dl_gain`` weights whose gain is ``junction`` at junctions and ``free`` at free ends
    (gain = exp(bound · tanh(bias + free_end · kind)), the other features 0)."""
    bound = HEADS["dl_gain"][1]
    for g in (junction, free):
        if not math.exp(-bound) < g < math.exp(bound):
            raise SystemExit(f"gain {g}: expected within (e^-{bound}, e^{bound})")
    bias = math.atanh(math.log(junction) / bound)
    w = [0.0] * len(HEADS["dl_gain"][0])
    w[0] = bias
    w[1] = math.atanh(math.log(free) / bound) - bias
    return w


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="directory for the grid files and records")
    ap.add_argument("--base", default="agents/learned/models/slot_ppo.zip")
    ap.add_argument("--env-id", default="robodraw/Draw-v0")
    ap.add_argument("--split", default="train")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--junction", default="0.6,0.8,1.0", help="gains at junctions")
    ap.add_argument("--free", default="0.6,0.8,1.0", help="gains at free ends")
    ap.add_argument("--starts", default="z0,calibrated", help=f"some of {list(STARTS)}")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "python benchmarks/residual_gain_scan.py " + shlex.join(argv or sys.argv[1:])
    base = str(Path(args.base).resolve())
    policies = [f"base={args.base}"]
    for gj in (float(x) for x in args.junction.split(",")):
        for gf in (float(x) for x in args.free.split(",")):
            if gj == 1.0 and gf == 1.0:
                continue  # the base itself
            name = f"j{round(gj * 100)}f{round(gf * 100)}"
            doc = to_json(gain_weights(gj, gf), {"algo": "grid point (set, not fitted)",
                                                 "gains": {"junction": gj, "free_end": gf},
                                                 "command": command}, ("dl_gain",), base)
            (out / f"{name}.json").write_text(json.dumps(doc, indent=1))
            policies.append(f"{name}={out / name}.json")
    from robodraw.cli import main as cli

    for start in args.starts.split(","):
        kw = {"split": args.split, **STARTS[start]}
        rc = cli(["compare", "--policies", ",".join(policies), "--env-id", args.env_id,
                  "--episodes", str(args.episodes), "--seed", str(args.seed),
                  "--env-kwargs", json.dumps(kw), "--out", str(out / f"cmp_{start}"),
                  "--record", str(out / f"scan_{start}.json"), "--paired", "base",
                  "--what", f"fixed Δl gains on {args.base} ({start}, {args.split} split): "
                            "junction gain jNN, free-end gain fNN (percent)"])
        if rc:
            return rc
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
