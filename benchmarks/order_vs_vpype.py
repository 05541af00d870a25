"""Stroke order against vpype's ``linesort`` (greedy, and greedy + 2-opt), reversal allowed.

vpype is not a dependency: run this in an environment that has it,

    python -m venv /tmp/vp && . /tmp/vp/bin/activate && pip install vpype -e .
    python benchmarks/order_vs_vpype.py --record docs/figures/order_vs_vpype.json

The instances are planners.bench's *report* instances (random strokes of 100/150/200, and 251
true strokes of 20 KanjiVG characters); the solver's kick budget was chosen on the tune ones.
vpype keeps the first line first, robodraw picks its first stroke freely (as a robot starting
from its park position would); pen-up travel is the plain distance in px. Times are wall-clock
medians of 3 runs in this process.
"""

from __future__ import annotations

import json
import time

import numpy as np

from planners.bench import order_instances
from planners.order import path_cost, solve_best


def _vpype_travel(starts: np.ndarray, ends: np.ndarray, two_opt: bool) -> tuple[float, float]:
    import vpype as vp
    import vpype_cli

    lc = vp.LineCollection()
    for s, e in zip(starts, ends):
        lc.append(np.array([complex(*s), complex(*e)]))
    times = []
    for _ in range(3):
        doc = vp.Document(lc.clone(list(lc)))
        t0 = time.perf_counter()
        out = vpype_cli.execute("linesort" + (" --two-opt" if two_opt else ""), doc)
        times.append(time.perf_counter() - t0)
    (layer,) = out.layers.values()
    travel = float(layer.pen_up_length()[0])
    return travel, float(np.median(times))


def main(argv: list[str] | None = None) -> None:
    import argparse
    from pathlib import Path

    from robodraw_core.records import provenance

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--record", type=Path, default=None,
                    help="write the rows with their provenance (the README's record)")
    args = ap.parse_args(argv)
    inst = order_instances("report")
    rows = []
    for s, e in inst:
        times = []
        for r in range(3):
            t0 = time.perf_counter()
            o, f = solve_best(s, e, allow_reverse=True, rng=np.random.default_rng(r))
            times.append(time.perf_counter() - t0)
        ours = path_cost(s, e, o, f)
        greedy, tg = _vpype_travel(s, e, two_opt=False)
        two, t2 = _vpype_travel(s, e, two_opt=True)
        rows.append({"strokes": len(s), "robodraw_px": round(ours, 1),
                     "robodraw_s": round(float(np.median(times)), 3),
                     "vpype_greedy_px": round(greedy, 1), "vpype_greedy_s": round(tg, 3),
                     "vpype_2opt_px": round(two, 1), "vpype_2opt_s": round(t2, 3),
                     "robodraw_vs_vpype_2opt": round(ours / two, 4)})
    print(json.dumps(rows, indent=1))
    if args.record:
        import vpype

        ratios = [r["robodraw_vs_vpype_2opt"] for r in rows]
        rec = {"schema": "robodraw.record/1", **provenance(), "vpype": vpype.__version__,
               "split": "report", "n": len(rows), "n_of": "instances",
               "statistics": "per instance: pen-up travel (px, plain distance) and the median "
                             "time of 3 runs; robodraw_vs_vpype_2opt is robodraw's travel over "
                             "vpype linesort --two-opt's",
               "ratio_best": min(ratios), "ratio_worst": max(ratios), "rows": rows}
        args.record.write_text(json.dumps(rec, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
