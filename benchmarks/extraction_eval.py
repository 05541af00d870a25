"""Evaluate stroke extraction on a split of the corpus, beside the naive skeleton-graph baseline.

The corpus (``planners.extract_corpus``) has a *tune* split, on which every extraction setting was
chosen, and a *report* split of other characters, whose figures the README quotes:

- KanjiVG characters rendered at 580 × 580 as a new user's drawings would be: line width
  3–12 px, ends that overshoot or stop short of the stroke they meet, wobble and blur;
- Kai glyphs (filled brush outlines from hanzi-writer-data, its stroke medians as the truth),
  and line drawings along those medians with each stroke's brush width (1–3 mm), ends run on
  past the strokes they meet, when that package is installed (see ``planners.stroke_bench``).

Reports the fraction of true strokes recovered whole by one extracted stroke, junction recall
and precision (pooled) and the median extraction time, per source and overall, for several
θ_thre and for the baseline. Choose settings with ``--split tune``; quote ``--split report``.

    PYTHONPATH=$PWD python benchmarks/extraction_eval.py --split report [--json] [--theta 10 45]
    PYTHONPATH=$PWD python benchmarks/extraction_eval.py --split tune --set spur_mic_factor=2.0
    PYTHONPATH=$PWD python benchmarks/extraction_eval.py --split tune --half 1 --theta 45 \
        --set pairing=learned --set pairing_model=/tmp/half0.json   # fitted on --half 0
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import yaml  # noqa: E402

from planners.extract import ExtractConfig  # noqa: E402
from planners.extract_corpus import evaluate, kai_corpus, line_corpus, split_corpus  # noqa: E402
from robodraw_core.configio import from_dict  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("tune", "report"), default="report")
    ap.add_argument("--theta", type=float, nargs="+", default=[10.0, 45.0])
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE extract override; repeat")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats per drawing (min)")
    ap.add_argument("--no-kai", action="store_true",
                    help="KanjiVG renderings only (no hanzi-writer-data sources)")
    ap.add_argument("--half", type=int, choices=(0, 1), default=None,
                    help="every other drawing only, starting at this one (KanjiVG, Kai, lines "
                         "pooled in that order, as benchmarks/fit_pairing.py --half counts "
                         "them): score a pairing model fitted on one half on the other")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    over = {}
    for kv in args.set:
        k, _, v = kv.partition("=")
        over[k] = yaml.safe_load(v)
    base = from_dict(ExtractConfig, over, "extract")
    sources = {"kanjivg": split_corpus(args.split)}
    if not args.no_kai:
        for name, part in (("kai", kai_corpus(args.split)), ("lines", line_corpus(args.split))):
            if part:
                sources[name] = part
    if args.half is not None:
        k = 0
        for name in list(sources):
            part = sources[name]
            sources[name] = [sd for i, sd in enumerate(part, start=k) if i % 2 == args.half]
            k += len(part)
    items = [sd for part in sources.values() for sd in part]
    rows = []
    default = base.theta_thre_deg
    for th in sorted(set(args.theta) | {default}):
        cfg = from_dict(ExtractConfig, {**over, "theta_thre_deg": th}, "extract")
        row: dict = {"method": f"extract θ={th:g}°" + (" (default)" if th == default else ""),
                     "theta_deg": th}
        for name, part in [("all", items), *sources.items()]:
            s = evaluate(part, cfg, repeats=args.repeats if name == "all" else 1)
            row[name] = {"recovered_whole": round(s.recovered, 4),
                         "junction_recall": round(s.junction_recall, 4),
                         "junction_precision": round(s.junction_precision, 4),
                         "median_ms": round(s.median_ms, 2)}
        rows.append(row)
    s = evaluate(items, naive=True, repeats=1)
    rows.append({"method": "naive skeleton graph", "theta_deg": None,
                 "all": {"recovered_whole": round(s.recovered, 4), "junction_recall": None,
                         "junction_precision": None, "median_ms": round(s.median_ms, 2)}})
    meta = {"split": args.split, "drawings": {k: len(v) for k, v in sources.items()},
            "true_strokes": s.n_strokes, "true_junctions": s.n_junctions, "size_px": 580,
            "overrides": over}
    if args.json:
        print(json.dumps({"corpus": meta, "rows": rows}))
        return 0
    print(f"{args.split} split: {meta['drawings']} drawings, {meta['true_strokes']} strokes, "
          f"{meta['true_junctions']} junctions, 580×580" + (f", overrides {over}" if over else ""))
    print(f"{'method':28s} {'part':8s} {'whole':>7s} {'j.recall':>9s} {'j.prec':>7s} {'ms':>7s}")
    for r in rows:
        for part in [k for k in ("all", *sources) if k in r]:
            v = r[part]
            jr = "" if v["junction_recall"] is None else f"{v['junction_recall']:.3f}"
            jp = "" if v["junction_precision"] is None else f"{v['junction_precision']:.3f}"
            print(f"{r['method']:28s} {part:8s} {v['recovered_whole']:7.3f} {jr:>9s} {jp:>7s} "
                  f"{v['median_ms']:7.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
