"""Evaluate stroke extraction on the KanjiVG corpus against the naive skeleton-graph baseline.

Renders ~70 KanjiVG characters' centrelines as uniform-width (8 px) line drawings at
580 × 580 (stroke ends that touch another stroke are snapped onto it), extracts strokes, and
reports the fraction of true strokes recovered whole by one extracted stroke, junction
recall/precision and the median extraction time, for several θ_thre and for the baseline.

    PYTHONPATH=$PWD python benchmarks/extraction_eval.py [--json] [--chars 一二三] [--theta 10 30]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from planners.corpus import CORPUS, corpus, evaluate  # noqa: E402
from planners.extract import ExtractConfig  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chars", default=CORPUS, help="characters to evaluate (default: the corpus)")
    ap.add_argument("--theta", type=float, nargs="+", default=[10.0, 20.0, 30.0, 45.0, 60.0])
    ap.add_argument("--width", type=float, default=8.0, help="rendered line width, px")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats per drawing (min)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    items = corpus(args.chars, 580, args.width)
    rows = []
    default = ExtractConfig().theta_thre_deg
    for th in sorted(set(args.theta) | {default}):
        s = evaluate(items, ExtractConfig(theta_thre_deg=th), repeats=args.repeats)
        rows.append({"method": f"extract θ={th:g}°" + (" (default)" if th == default else ""),
                     "theta_deg": th, "recovered_whole": s.recovered,
                     "junction_recall": s.junction_recall,
                     "junction_precision": s.junction_precision, "median_ms": s.median_ms})
    s = evaluate(items, naive=True, repeats=args.repeats)
    rows.append({"method": "naive skeleton graph", "theta_deg": None, "recovered_whole": s.recovered,
                 "junction_recall": None, "junction_precision": None, "median_ms": s.median_ms})
    meta = {"characters": len(items), "true_strokes": s.n_strokes, "true_junctions": s.n_junctions,
            "size_px": 580, "width_px": args.width}
    if args.json:
        print(json.dumps({"corpus": meta, "rows": rows}))
        return 0
    print(f"KanjiVG corpus: {meta['characters']} characters, {meta['true_strokes']} strokes, "
          f"{meta['true_junctions']} junctions, 580×580, {args.width:g} px lines")
    print(f"{'method':28s} {'whole':>7s} {'j.recall':>9s} {'j.prec':>7s} {'ms':>7s}")
    for r in rows:
        jr = "" if r["junction_recall"] is None else f"{r['junction_recall']:.3f}"
        jp = "" if r["junction_precision"] is None else f"{r['junction_precision']:.3f}"
        print(f"{r['method']:28s} {r['recovered_whole']:7.3f} {jr:>9s} {jp:>7s} {r['median_ms']:7.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
