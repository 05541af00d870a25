"""Evaluate GA stroke generation on Kai strokes (hanzi-writer-data) for several settings.

    PYTHONPATH=$PWD python benchmarks/stroke_eval.py --n 10 --set template=water_drop --set refine_rounds=0

Prints one JSON line per setting: median/min IoU, median seconds, the disc baseline's median IoU.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import yaml

from planners.configio import from_dict
from planners.stroke_bench import bench_strokes, disc_baseline
from planners.stroke_ga import StrokeGAConfig, generate_stroke, iou


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10, help="strokes (spread over the benchmark characters)")
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE override (YAML value); repeat")
    ap.add_argument("--variants", action="append", default=[],
                    help="a whole setting as 'k=v,k=v'; one result line each (default: the defaults)")
    args = ap.parse_args()
    strokes, source = bench_strokes(args.n)
    base = [iou(disc_baseline(m), m) for m, _ in strokes]
    common = dict(kv.split("=", 1) for kv in args.set)
    variants = args.variants or [""]
    for v in variants:
        over = dict(common)
        over.update(dict(kv.split("=", 1) for kv in v.split(",") if kv))
        cfg = from_dict(StrokeGAConfig, {k: yaml.safe_load(x) for k, x in over.items()})
        ious, secs = [], []
        for k, (m, start) in enumerate(strokes):
            t = time.perf_counter()
            r = generate_stroke(m, cfg, np.random.default_rng(k), start_hint=start)
            secs.append(time.perf_counter() - t)
            ious.append(r.iou)
        print(json.dumps({"setting": over, "n": len(strokes), "source": source,
                          "iou_median": round(float(np.median(ious)), 4), "iou_min": round(float(np.min(ious)), 4),
                          "seconds_median": round(float(np.median(secs)), 3),
                          "disc_baseline_iou_median": round(float(np.median(base)), 4),
                          "ious": [round(x, 3) for x in ious]}), flush=True)


if __name__ == "__main__":
    main()
