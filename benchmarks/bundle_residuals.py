"""Write one residual model file for both tasks from each task's own model file.

    python benchmarks/bundle_residuals.py --out agents/learned/models/corrector.json \
        --junctions agents/learned/models/residual_slot_fe.json \
        --strokes agents/learned/models/residual_ilc.json

``robodraw evaluate / compare / run --policy FILE`` then acts with the section for the task
the env poses (agents/learned/residual.py ``task_of``): the thesis's junction-level task
(``Draw-v0``, ``DrawFull-v0``, the robot) or the faithful stroke-level one
(``DrawFaithful-v0``). Each section is its model file's content, training record included.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learned.residual import bundle  # noqa: E402
from robodraw_core.errors import InputError  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--junctions", help="the thesis task's residual model (.json)")
    ap.add_argument("--strokes", help="the faithful task's residual model (.json)")
    args = ap.parse_args(argv)
    sources = {t: p for t, p in (("junctions", args.junctions), ("strokes", args.strokes)) if p}
    models = {}
    for task, path in sources.items():
        try:
            models[task] = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{path}: cannot read a residual model ({exc})") from None
    Path(args.out).write_text(json.dumps(bundle(models, sources), indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
