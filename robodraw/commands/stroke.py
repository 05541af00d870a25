"""``robodraw stroke IMAGE``: GA full brush-stroke generation (thesis chapter 6).

Each stroke is planned as a walk over its skeleton refined by the GA started from it
(``source`` ``walk_ga``, or ``skeleton`` where the GA found nothing better; ``other_iou`` is
the walk's own IoU); ``--scratch-ga`` also runs the chapter-6 GA from scratch and keeps the
better (``source`` ``ga`` when it wins, ``other_iou`` what the other got).

Writes ``DIR/stroke.png`` (the rendered strokes, input size, ink black on white),
``DIR/plan.json`` (the executable plan: per-point depth and brush rotation),
``DIR/strokes.json`` (per stroke: trajectory, pressure, z, IoU, seconds, objective per
generation) and ``DIR/objective.png`` (best objective per generation, log scale, Fig 6.13b).
"""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("stroke", help="generate brush strokes with the GA (chapter 6)")
    p.add_argument("image", help="stroke or character image (dark ink on light paper)")
    p.add_argument("--template", choices=("circular_spray", "water_drop", "water_drop_spray"),
                   help="brush template library (default from the config: circular_spray)")
    p.add_argument("--mode", choices=("auto", "single", "character"), default="auto",
                   help="single: the image is one stroke; character: separate, order and "
                        "recombine strokes; auto: character when more than one stroke is found")
    p.add_argument("--config", help="YAML file with a 'stroke' section (see configs/stroke.yaml)")
    p.add_argument("--scratch-ga", action="store_true",
                   help="also run the chapter-6 GA from scratch (about 13 s a stroke) and keep "
                        "it where it paints better")
    p.add_argument("--generations", type=int, help="override N_gen (the GA from scratch)")
    p.add_argument("--population", type=int, help="override N_ind (the GA from scratch)")
    p.add_argument("--px-per-mm", type=float, help="image scale (default 1/0.3: 0.3 mm per px)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--out", help="output folder (created)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def _stroke_dict(r: object) -> dict:
    import numpy as np

    info = r.summary()
    info["objective_final"] = info.pop("objective")
    return {**info, "points": np.round(r.points, 2).tolist(),
            "pressure": np.round(r.pressure, 3).tolist(),
            "width_px": np.round(r.width_px, 2).tolist(), "z_mm": np.round(r.z_mm, 4).tolist(),
            "rotation_deg": np.round(r.angle_deg, 2).tolist(),
            "objective": [round(float(v), 2) for v in r.history],
            "refine_objective": [round(float(v), 2) for v in r.refine_history]}


def _plot(results: list, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    for k, r in enumerate(results):
        h, f = r.history, r.refine_history
        (line,) = ax.plot(range(len(h)), h, label=f"stroke {k}")
        if len(f):  # the local search after the GA, one point per round, dashed
            ax.plot(len(h) - 1 + np.arange(len(f)), f, "--", color=line.get_color())
    ax.set_yscale("log")
    ax.set_xlabel("generation (dashed: refinement rounds)")
    ax.set_ylabel("best objective")
    ax.set_title("GA stroke generation (thesis Fig 6.13b)")
    if len(results) <= 12:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run(args: argparse.Namespace) -> int:
    import json
    import time
    from pathlib import Path

    import cv2
    import numpy as np

    from planners.drawing_io import load_drawing
    from planners.stroke_character import generate_character, split_strokes
    from planners.stroke_config import load_stroke_config
    from planners.stroke_ga import plan_stroke
    from planners.stroke_plan import results_to_plan
    from planners.stroke_result import iou
    from robodraw_core.errors import ConfigError

    overrides: dict = {}
    if args.template:
        overrides["template"] = args.template
    if args.generations is not None:
        overrides["n_gen"] = args.generations
    if args.population is not None:
        overrides["n_ind"] = args.population
    if args.px_per_mm is not None:
        overrides["px_per_mm"] = args.px_per_mm
    if args.scratch_ga:
        overrides["scratch_ga"] = True
    cfg = load_stroke_config(args.config, overrides)
    if args.px_per_mm is not None and not args.px_per_mm > 0:
        raise ConfigError(f"--px-per-mm: expected a positive number, got {args.px_per_mm}")
    drawing = load_drawing(args.image, cfg.px_per_mm)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    mode = args.mode
    if mode == "auto":
        masks, _ = split_strokes(drawing.ink, cfg.px_per_mm)
        mode = "character" if len(masks) > 1 else "single"
    if mode == "character":
        res = generate_character(drawing.ink, cfg, rng)
        strokes, image, ink, plan = res.strokes, res.image, res.ink, res.plan
    else:
        r = plan_stroke(drawing.ink, cfg, rng)
        strokes, image, ink = [r], r.image, r.ink
        plan = results_to_plan([r], drawing.shape, cfg.px_per_mm)
    plan.source = str(args.image)
    seconds = time.perf_counter() - t0
    total_iou = iou(ink, drawing.ink)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(out / "stroke.png"), image)
        plan.save(out / "plan.json")
        per_stroke = {"strokes": [_stroke_dict(r) for r in strokes]}
        (out / "strokes.json").write_text(json.dumps(per_stroke), encoding="utf-8")
        _plot(strokes, str(out / "objective.png"))
    summary = {"image": str(args.image), "mode": mode, "template": cfg.template,
               "n_strokes": len(strokes), "iou": round(total_iou, 4), "seconds": round(seconds, 3),
               "strokes": [_stroke_dict(r) for r in strokes]}
    if args.out:
        summary["out"] = str(args.out)
    if args.json:
        print(json.dumps(summary))
    else:
        for k, r in enumerate(strokes):
            if r.source == "ga":
                how = f"objective {r.history[0]:.0f} → {r.history[-1]:.0f}"
            elif cfg.scratch_ga:
                how = f"skeleton walk (GA from scratch reached IoU {r.other_iou:.3f})"
            elif r.source == "walk_ga":
                how = f"the GA from the skeleton walk (the walk alone: IoU {r.other_iou:.3f})"
            else:
                how = "skeleton walk (its GA found nothing better)"
            print(f"stroke {k}: IoU {r.iou:.3f} ({r.source}), {r.seconds:.2f} s, {how}, "
                  f"depth {r.z_mm.min():.2f}..{r.z_mm.max():.2f} mm")
        print(f"{len(strokes)} stroke(s), IoU {total_iou:.3f}, {seconds:.2f} s"
              + (f"; wrote {args.out}/stroke.png, plan.json, strokes.json, objective.png"
                 if args.out else ""))
    return 0
