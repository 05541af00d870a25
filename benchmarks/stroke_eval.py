"""Evaluate GA stroke generation on Kai strokes (hanzi-writer-data) for several settings.

Choose settings on ``--split tune`` (the strokes of 永天中之); quote ``--split report``
(水火木心手月).
Start points are estimated from each stroke's shape unless ``--given-start``.

    PYTHONPATH=$PWD python benchmarks/stroke_eval.py --split tune --n 10 --set template=water_drop
    PYTHONPATH=$PWD python benchmarks/stroke_eval.py --split report

Prints one JSON line per setting: the GA's median IoU and paired mean margin over the disc
baseline, the stroke planner's (better of the GA and the skeleton walk), and median seconds.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import yaml

from planners.stroke_bench import bench_strokes, disc_baseline
from planners.stroke_config import StrokeGAConfig
from planners.stroke_ga import generate_stroke
from planners.stroke_result import iou
from planners.stroke_skeleton import skeleton_plan
from planners.stroke_walk_ga import refine_walk
from robodraw_core.configio import from_dict


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=99,
                    help="strokes (spread over the split's characters)")
    ap.add_argument("--split", choices=("tune", "report"), default="tune")
    ap.add_argument("--given-start", action="store_true", help="give the GA the true start point")
    ap.add_argument("--set", action="append", default=[],
                    help="KEY=VALUE override (YAML value); repeat")
    ap.add_argument("--variants", action="append", default=[],
                    help="a whole setting as 'k=v,k=v'; one result line each "
                         "(default: the defaults)")
    args = ap.parse_args()
    strokes, source = bench_strokes(args.n, split=args.split)
    base = np.array([iou(disc_baseline(m), m) for m, _ in strokes])
    common = dict(kv.split("=", 1) for kv in args.set)
    variants = args.variants or [""]
    for v in variants:
        over = dict(common)
        over.update(dict(kv.split("=", 1) for kv in v.split(",") if kv))
        cfg = from_dict(StrokeGAConfig, {k: yaml.safe_load(x) for k, x in over.items()})
        ious, plan, secs, walk_ga, gain, w_secs = [], [], [], [], [], []
        for k, (m, start) in enumerate(strokes):
            hint = start if args.given_start else None
            t = time.perf_counter()
            r = generate_stroke(m, cfg, np.random.default_rng(k), start_hint=hint)
            secs.append(time.perf_counter() - t)
            t = time.perf_counter()
            sk = skeleton_plan(m, cfg, hint)
            rw = refine_walk(m, cfg, np.random.default_rng(k), hint, walk=sk)
            w_secs.append(time.perf_counter() - t)
            ious.append(r.iou)
            walk_ga.append(rw.iou)
            gain.append(rw.iou - sk.iou)
            plan.append(max(r.iou, rw.iou))
        print(json.dumps({"setting": over, "split": args.split, "n": len(strokes), "source": source,
                          "start": "given" if args.given_start else "estimated",
                          "ga_iou_median": round(float(np.median(ious)), 4),
                          "ga_iou_min": round(float(np.min(ious)), 4),
                          "ga_margin_vs_disc": round(float(np.mean(np.array(ious) - base)), 4),
                          "planner_iou_median": round(float(np.median(plan)), 4),
                          "planner_margin_vs_disc": round(float(np.mean(np.array(plan) - base)), 4),
                          "walk_ga_iou_median": round(float(np.median(walk_ga)), 4),
                          "walk_ga_margin_vs_disc": round(float(np.mean(np.array(walk_ga) - base)),
                                                          4),
                          "walk_ga_improved": int((np.array(gain) > 0).sum()),
                          "walk_ga_gain_median": round(float(np.median(gain)), 4),
                          "walk_ga_seconds_median": round(float(np.median(w_secs)), 3),
                          "seconds_median": round(float(np.median(secs)), 3),
                          "disc_baseline_iou_median": round(float(np.median(base)), 4),
                          "ious": [round(x, 3) for x in ious]}), flush=True)


if __name__ == "__main__":
    main()
