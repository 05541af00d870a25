"""Paired differences of one policy against the others of a ``robodraw compare`` run.

Every policy of a compare run plays the same seeds, so the difference of two policies is
measured episode by episode (:func:`agents.evaluation.stats.paired_difference`: a paired
bootstrap over seeds). Prints a table and writes a JSON record::

    python benchmarks/paired_report.py runs/cmp-test/compare.json --policy learned \
        --out docs/fits/learned_vs_handmade_test_580.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from agents.evaluation.stats import PAIRED_FIGURES, paired_difference

#: the summary figures a record keeps of every policy (with their CIs)
SUMMARY_KEYS = ("success_rate", "median_iterations", "mean_iterations", "mean_final_f1",
                "mean_final_f1_tolerant", "faithful_rate", "mean_ink_outside")


def report(compare: dict, policy: str) -> dict:
    """{other policy (and env kwargs): {figure: paired difference}} for ``policy``."""
    rows = compare["policies"]
    mine = [p for p in rows if p["name"] == policy]
    if not mine:
        raise SystemExit(f"no policy {policy!r} in the compare run; it has "
                         f"{sorted({p['name'] for p in rows})}")
    out: dict = {"policy": policy, "env_id": compare.get("env_id"), "seed": compare.get("seed"),
                 "episodes": compare.get("episodes"), "ci": compare.get("ci"),
                 "summaries": [{"name": p["name"], "env_kwargs": p.get("env_kwargs"),
                                **{k: p["summary"].get(k) for k in SUMMARY_KEYS}} for p in rows],
                 "against": []}
    for m in mine:
        for other in rows:
            if other["name"] == policy or other.get("env_kwargs") != m.get("env_kwargs"):
                continue
            diffs = {f: paired_difference(m["episodes"], other["episodes"], f)
                     for f in PAIRED_FIGURES}
            out["against"].append({"other": other["name"], "env_kwargs": m.get("env_kwargs"),
                                   "differences": diffs})
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("compare", type=Path)
    ap.add_argument("--policy", default="learned")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--command", default=None,
                    help="the compare command, for a compare.json that does not record it")
    args = ap.parse_args(argv)
    compare = json.loads(args.compare.read_text())
    rec = report(compare, args.policy)
    rec["source"] = str(args.compare)
    rec["run"] = dict(compare.get("run") or {})  # the compare's provenance (command, commit, machine)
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
