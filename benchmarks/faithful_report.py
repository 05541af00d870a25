"""The README's faithful-task record (``docs/figures/faithful_test.json``) and its table.

    python benchmarks/faithful_report.py collect OUT.json RUN1.json RUN2.json ...   # records of
        # benchmarks/tune_ilc.py run --out …, episodes kept without their per-execution rows
    python benchmarks/faithful_report.py table docs/figures/faithful_test.json         # markdown

Every row says its statistic: success (Wilson 95 % CI), median executions over accepted
episodes (bootstrap CI), means over episodes (bootstrap CI) of the final figures.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

KEEP_EPISODE = ("seed", "iterations", "success", "reason", "final_reasons", "final_f1",
                "final_f1_tolerant", "final_iou", "width_error", "centreline_mean_mm",
                "centreline_p95_mm", "end_reached_fraction", "end_over_mm", "junction_fraction",
                "faithful", "z_mm")
def collect(out: str, paths: list[str]) -> None:
    doc = {"what": "policies on the test split (drawings, brushes, papers none of it was tuned "
                   "on), 580 px, pymunk tuft, camera, true H; episode k uses seed 9000 + k, "
                   "the same for every policy", "runs": []}
    for p in paths:
        d = json.loads(Path(p).read_text())
        for r in d["results"]:
            doc["runs"].append({
                "command": d["command"], "commit": d["commit"], "machine": d["machine"],
                "policy": r["policy"], "settings": r["settings"], "env_id": r["env_id"],
                "env_kwargs": r["env_kwargs"], "seeds": r["seeds"], "seconds": r["seconds"],
                "summary": {k: r[k] for k in r if k.startswith(("success", "median", "mean"))},
                "ci": r["ci"],
                "episodes": [{k: e.get(k) for k in KEEP_EPISODE} for e in r["episodes"]]})
    Path(out).write_text(json.dumps(doc, indent=1))


def table(path: str) -> str:
    """The table ``robodraw figures`` renders into the README (``faithful``)."""
    from agents.reports.figures import faithful_rows

    return "\n".join(faithful_rows(json.loads(Path(path).read_text())))


if __name__ == "__main__":
    if sys.argv[1] == "collect":
        collect(sys.argv[2], sys.argv[3:])
    else:
        print(table(sys.argv[2]))
