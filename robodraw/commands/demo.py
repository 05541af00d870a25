"""``robodraw demo`` (interim): plan the bundled drawing and write its preview and plan.

Until the env's full loop lands, the demo runs the planner on the bundled line drawing
(``pavilion.png``, 580 × 580 px at 0.3 mm/px like the thesis's case 1) and writes
``plan.json``, ``preview.svg`` and ``plan.nc`` into the output folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def bundled_drawing(name: str = "pavilion.png") -> Path:
    """Path of a drawing shipped in ``robodraw_env/data/drawings`` (without importing the env)."""
    import importlib.util

    spec = importlib.util.find_spec("robodraw_env")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("robodraw_env is not installed")
    p = Path(next(iter(spec.submodule_search_locations))) / "data" / "drawings" / name
    if not p.is_file():
        raise FileNotFoundError(f"bundled drawing {name} not found at {p}")
    return p


def plan_demo(out_dir: str | Path, drawing: str | Path | None = None, seed: int = 0) -> dict:
    """Plan ``drawing`` (default: the bundled one); write plan.json, preview.svg, plan.nc."""
    import numpy as np

    from planners.export_gcode import plan_to_gcode
    from planners.export_svg import plan_to_svg
    from planners.pipeline import plan_file
    from planners.settings import load_planner_config

    cfg = load_planner_config()
    src = Path(drawing) if drawing is not None else bundled_drawing()
    res = plan_file(src, cfg, rng=np.random.default_rng(seed))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"plan": out / "plan.json", "svg": out / "preview.svg", "gcode": out / "plan.nc"}
    res.plan.save(files["plan"])
    files["svg"].write_text(plan_to_svg(res.plan, res.drawing), encoding="utf-8")
    files["gcode"].write_text(plan_to_gcode(res.plan, cfg.gcode), encoding="utf-8")
    plan = res.plan
    return {
        "drawing": str(src),
        "strokes": len(plan.strokes),
        "junctions": sum(j.kind == "junction" for j in plan.junctions),
        "pen_up_px": round(plan.pen_up_px(), 3),
        "pen_up_mm": round(plan.pen_up_px() / plan.px_per_mm, 3),
        "seconds": round(res.seconds, 4),
        "files": {k: str(v) for k, v in files.items()},
    }


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="plan the bundled drawing and write its SVG preview")
    p.add_argument("--out", default="robodraw-demo", help="output folder (default: robodraw-demo)")
    p.add_argument("--drawing", help="another image instead of the bundled pavilion.png")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json

    info = plan_demo(args.out, args.drawing)
    if args.json:
        print(json.dumps(info))
    else:
        print(f"planned {info['drawing']}: {info['strokes']} strokes, {info['junctions']} "
              f"junctions, pen-up {info['pen_up_mm']:.0f} mm, {info['seconds'] * 1000:.0f} ms")
        for k, v in info["files"].items():
            print(f"  {k:6s} {v}")
    return 0
