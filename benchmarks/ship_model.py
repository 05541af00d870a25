"""Copy a training run's model into ``agents/learned/models/`` with its provenance and training curve.

    python benchmarks/ship_model.py runs/slot --which best --name slot_ppo

Writes NAME.zip (the SB3 model), NAME.json (the command, config, seed, wall time, timesteps
and the validation scores seen during training) and NAME_curve.png (training reward and the
validation evaluations against steps).
"""

from __future__ import annotations

import argparse
import glob
import json
import shutil
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--which", choices=("best", "final"), default="best")
    ap.add_argument("--name", default="slot_ppo")
    ap.add_argument("--command", default="")
    args = ap.parse_args()
    run = Path(args.run_dir)
    src = run / ("best_model.zip" if args.which == "best" else "model.zip")
    out = ROOT / "agents" / "learned" / "models"
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(src, out / f"{args.name}.zip")
    meta = json.loads((run / "model.json").read_text())
    meta["shipped"] = args.which
    if args.command:  # train() records its own command; this is for runs that predate it
        meta["command"] = args.command
    ev = run / "eval" / "evaluations.npz"
    curve: dict[str, list] = {}
    if ev.is_file():
        e = np.load(ev)
        curve = {"timesteps": e["timesteps"].tolist(),
                 "val_mean_return": e["results"].mean(1).round(4).tolist(),
                 "val_mean_executions": e["ep_lengths"].mean(1).round(3).tolist()}
        meta["validation"] = {**curve, **{k: v for k, v in (meta.get("validation") or {}).items()
                                          if k not in curve}}
    (out / f"{args.name}.json").write_text(json.dumps(meta, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agents.reports.tensorboard import read_scalars

    fig, ax = plt.subplots(1, 2, figsize=(8, 3))
    tb = glob.glob(str(run / "tb" / "*"))
    if tb:
        s = read_scalars(tb[0]).get("rollout/ep_rew_mean", [])
        if s:
            ax[0].plot(*zip(*s))
    ax[0].set_title("training: mean episode return")
    ax[0].set_xlabel("steps")
    if curve:
        ax[1].plot(curve["timesteps"], curve["val_mean_return"], "o-", label="return")
        ax2 = ax[1].twinx()
        ax2.plot(curve["timesteps"], curve["val_mean_executions"], "s--", color="C1",
                 label="executions")
        ax2.set_ylabel("mean executions")
    ax[1].set_title("validation split (EvalCallback)")
    ax[1].set_xlabel("steps")
    fig.tight_layout()
    fig.savefig(out / f"{args.name}_curve.png", dpi=90)
    print(f"shipped {out / (args.name + '.zip')}")


if __name__ == "__main__":
    main()
