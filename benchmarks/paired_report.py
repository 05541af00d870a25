"""Paired differences of one policy against the others of a ``robodraw compare`` run.

Every policy of a compare run plays the same seeds, so the difference of two policies is
measured episode by episode (:func:`agents.evaluation.stats.paired_difference`: a paired
bootstrap over seeds). Prints a table and writes a JSON record::

    python benchmarks/paired_report.py runs/cmp-test/compare.json --policy learned \
        --out docs/figures/learned_vs_handmade_test_580.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.evaluation.compare_record import compare_record


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("compare", type=Path)
    ap.add_argument("--policy", default="learned")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--command", default=None,
                    help="the compare command, for a compare.json that does not record it")
    args = ap.parse_args(argv)
    compare = json.loads(args.compare.read_text())
    try:
        rec = compare_record(compare, args.policy)
    except KeyError as exc:
        raise SystemExit(str(exc)) from None
    rec["source"] = str(args.compare)
    if args.command and not rec["run"].get("command"):
        rec["run"]["command"] = args.command
    for row in rec["against"]:
        cells = []
        for f, d in row["differences"].items():
            if d is None:
                continue
            mark = "*" if d["excludes_zero"] else ""
            cells.append(f"{f} {d['difference']:+.3f} [{d['ci'][0]:+.3f}, {d['ci'][1]:+.3f}]{mark}")
        print(f"{args.policy} − {row['other']} {json.dumps(row['env_kwargs'])}: " + "; ".join(cells))
    if args.out:
        args.out.write_text(json.dumps(rec, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
