"""Benchmark of GA stroke generation on real Kai-style strokes, beside the disc baseline.

Strokes come from the npm package ``hanzi-writer-data`` (per-character JSON: each stroke's
outline as an SVG path and its median, from the Arphic PL KaitiM fonts via Make Me a Hanzi).
It is not bundled; fetch it once with::

    mkdir -p ~/.cache/robodraw && cd ~/.cache/robodraw
    npm pack hanzi-writer-data && tar xzf hanzi-writer-data-*.tgz

or point ``ROBODRAW_HANZI_DATA`` at the unpacked ``package`` folder. Without it the benchmark
uses synthetic tapered strokes and says so (``stroke_source``).

The *disc baseline* paints a disc of the distance-transform radius at every skeleton pixel: it
reaches about 0.95 IoU but is no brush plan (hundreds of disconnected stamps, no trajectory).
``planners.stroke_skeleton`` makes it one (a walk over the skeleton). Strokes are split: the
GA's settings were chosen on ``BENCH_CHARS`` (tune), figures are quoted on ``REPORT_CHARS``.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from skimage.morphology import skeletonize

from robodraw_core.errors import InputError
from robodraw_core.records import Described, FigureSpec

BENCH_CHARS = "永天中之"
# The GA's departures and settings were chosen on the strokes of BENCH_CHARS (the tune split);
# figures are quoted on the strokes of these characters, which were never used to choose any.
REPORT_CHARS = "水火木心手月"


def hanzi_data_dir() -> Path | None:
    env = os.environ.get("ROBODRAW_HANZI_DATA")
    cands = [Path(env)] if env else []
    cands.append(Path.home() / ".cache" / "robodraw" / "package")
    cands.append(Path.home() / ".cache" / "robodraw" / "hanzi-writer-data" / "package")
    for c in cands:
        if (c / "永.json").is_file():
            return c
    return None


def _path_polygon(d: str, n: int = 8) -> np.ndarray:
    """Flatten an SVG path of M/L/Q/C/Z commands (absolute) into a polygon."""
    toks = re.findall(r"[MLQCZ]|-?\d+(?:\.\d+)?", d)
    pts: list[np.ndarray] = []
    cur = np.zeros(2)
    cmd = "M"
    i = 0
    us = np.linspace(0, 1, n + 1)[1:]
    while i < len(toks):
        if toks[i] in "MLQCZ":
            cmd = toks[i]
            i += 1
            if cmd == "Z":
                continue
        nums = {"M": 2, "L": 2, "Q": 4, "C": 6}[cmd]
        v = np.array([float(t) for t in toks[i:i + nums]])
        i += nums
        if cmd in ("M", "L"):
            cur = v
            pts.append(cur)
        elif cmd == "Q":
            c, e = v[:2], v[2:]
            pts.extend((1 - u) ** 2 * cur + 2 * u * (1 - u) * c + u * u * e for u in us)
            cur = e
        else:
            c1, c2, e = v[:2], v[2:4], v[4:]
            pts.extend((1 - u) ** 3 * cur + 3 * u * (1 - u) ** 2 * c1
                       + 3 * u * u * (1 - u) * c2 + u**3 * e
                       for u in us)
            cur = e
    return np.array(pts)


def hanzi_strokes(char: str, size: int = 512,
                  data_dir: Path | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(mask, median)`` per stroke of ``char`` rendered at ``size`` px (median: (k, 2) px)."""
    base = data_dir or hanzi_data_dir()
    if base is None or not (base / f"{char}.json").is_file():
        raise InputError(f"hanzi-writer-data for {char!r} not found; "
                         "see planners.stroke_bench docs")
    d = json.loads((base / f"{char}.json").read_text(encoding="utf-8"))
    s = size / 1024.0
    out = []
    for path, med in zip(d["strokes"], d["medians"]):
        poly = _path_polygon(path)
        # font units: y up, 900 ascent
        poly = np.stack([poly[:, 0] * s, (900 - poly[:, 1]) * s], axis=1)
        img = np.zeros((size, size), np.uint8)
        cv2.fillPoly(img, [np.round(poly * 16).astype(np.int32)], 1, cv2.LINE_8, 4)
        m = np.asarray(med, float)
        out.append((img.astype(bool), np.stack([m[:, 0] * s, (900 - m[:, 1]) * s], axis=1)))
    return out


def synthetic_stroke(rng: np.random.Generator, size: int = 320) -> tuple[np.ndarray, np.ndarray]:
    """A tapered, curved brush-like stroke (press at the start, thin tail) and its start point."""
    a = rng.uniform(0.15, 0.3, 2) * size
    b = rng.uniform(0.7, 0.85, 2) * size
    c = (a + b) / 2 + rng.normal(0, 0.12 * size, 2)
    t = np.linspace(0, 1, 300)[:, None]
    pts = (1 - t) ** 2 * a + 2 * t * (1 - t) * c + t**2 * b
    w0 = rng.uniform(0.06, 0.1) * size
    r = (w0 * (1.0 - 0.75 * t[:, 0] ** 1.5)
         * (0.85 + 0.15 * np.sin(np.pi * np.minimum(t[:, 0] * 4, 1))))
    img = np.zeros((size, size), np.uint8)
    for p, rr in zip(pts, r):
        cv2.circle(img, (int(round(p[0] * 16)), int(round(p[1] * 16))), int(round(rr * 16)), 1, -1,
                   cv2.LINE_8, 4)
    return img.astype(bool), a


def disc_baseline(mask: np.ndarray) -> np.ndarray:
    """A disc of the distance-transform radius at every skeleton pixel (no trajectory)."""
    m = np.asarray(mask).astype(bool)
    dt = cv2.distanceTransform(np.pad(m, 1).astype(np.uint8), cv2.DIST_L2,
                               cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    out = np.zeros(m.shape, np.uint8)
    ys, xs = np.nonzero(skeletonize(m))
    for x, y in zip(xs, ys):
        cv2.circle(out, (int(x), int(y)), int(round(dt[y, x])), 1, -1)
    return out.astype(bool)


def bench_strokes(n: int, seed: int = 0,
                  split: str = "tune") -> tuple[list[tuple[np.ndarray, np.ndarray]], str]:
    """``n`` benchmark strokes (mask, true start point) of a split, and where they come from.

    The true start (the median's first point) is for reference only: the benchmark estimates
    the start from the stroke's shape (the calligraphic default), as a new user's input would.
    """
    from planners.reserved import check_unreserved

    chars = check_unreserved(BENCH_CHARS if split == "tune" else REPORT_CHARS, "stroke bench")
    base = hanzi_data_dir()
    if base is not None:
        strokes: list[tuple[np.ndarray, np.ndarray]] = []
        for ch in chars:
            for m, med in hanzi_strokes(ch, 512, base):
                strokes.append((m, med[0]))
        idx = np.linspace(0, len(strokes) - 1, min(n, len(strokes))).round().astype(int)
        return ([strokes[i] for i in idx],
                f"hanzi-writer-data Kai strokes of {chars} ({split} split)")
    rng = np.random.default_rng(seed + (0 if split == "tune" else 1000))
    return [synthetic_stroke(rng) for _ in range(n)], \
        f"synthetic tapered strokes ({split} split; hanzi-writer-data not found)"


def evaluate_strokes(strokes: list[tuple[np.ndarray, np.ndarray]],
                     cfg: Any | None = None) -> dict[str, Any]:
    """GA alone, the skeleton walk, the GA started from the walk (``stroke_walk_ga``: how
    often and by how much it improves on its seed), the stroke planner (the better of the GA
    and the refined walk) and the disc baseline on ``strokes``, start points estimated:
    medians, paired margins, times."""
    from planners.stroke_config import StrokeGAConfig
    from planners.stroke_ga import generate_stroke
    from planners.stroke_result import iou
    from planners.stroke_skeleton import skeleton_plan
    from planners.stroke_walk_ga import refine_walk

    cfg = cfg or StrokeGAConfig()
    ga, plan, walk, base, secs, cpu, src = [], [], [], [], [], [], []
    refined, r_secs = [], []
    for k, (m, _true_start) in enumerate(strokes):
        t, c = time.perf_counter(), time.process_time()
        r = generate_stroke(m, cfg, np.random.default_rng(k))  # start estimated, not given
        t_walk = time.perf_counter()
        sk = skeleton_plan(m, cfg)
        rw = refine_walk(m, cfg, np.random.default_rng(k), walk=sk)  # the GA from the walk
        t_end = time.perf_counter()
        secs.append(t_end - t)
        r_secs.append(t_end - t_walk)
        cpu.append(time.process_time() - c)  # CPU time: what one free core would take
        ga.append(r.iou)
        walk.append(sk.iou)
        refined.append(rw.iou)
        plan.append(max(r.iou, rw.iou))
        src.append("ga" if r.iou >= rw.iou else "walk")
        base.append(iou(disc_baseline(m), m))
    ga_a, plan_a, base_a = np.array(ga), np.array(plan), np.array(base)
    ref_a, walk_a = np.array(refined), np.array(walk)
    gain = ref_a - walk_a
    return {
        "stroke_walk_ga_iou": round(float(np.median(ref_a)), 4),
        "stroke_walk_ga_margin_vs_disc": round(float(np.mean(ref_a - base_a)), 4),
        "stroke_walk_ga_improved": f"{int((gain > 0).sum())}/{len(gain)}",
        "stroke_walk_ga_below_seed": f"{int((gain < 0).sum())}/{len(gain)}",
        "stroke_walk_ga_gain": round(float(np.median(gain)), 4),
        "stroke_walk_ga_gain_mean": round(float(np.mean(gain)), 4),
        "stroke_walk_ga_seconds": round(float(np.median(r_secs)), 3),
        "stroke_walk_ga_seconds_max": round(float(np.max(r_secs)), 3),
        "stroke_iou": round(float(np.median(plan_a)), 4),
        "stroke_iou_min": round(float(np.min(plan_a)), 4),
        "stroke_margin_vs_disc": round(float(np.mean(plan_a - base_a)), 4),
        "stroke_ga_iou": round(float(np.median(ga_a)), 4),
        "stroke_ga_margin_vs_disc": round(float(np.mean(ga_a - base_a)), 4),
        "stroke_skeleton_walk_iou": round(float(np.median(walk_a)), 4),
        "stroke_disc_baseline_iou": round(float(np.median(base_a)), 4),
        "stroke_ga_chosen": f"{src.count('ga')}/{len(src)}",
        "stroke_seconds": round(float(np.median(secs)), 3),
        "stroke_seconds_max": round(float(np.max(secs)), 3),
        "stroke_cpu_seconds": round(float(np.median(cpu)), 3),
        "stroke_cpu_seconds_max": round(float(np.max(cpu)), 3),
        "stroke_n": len(strokes),
        "stroke_template": cfg.template,
    }


def run_benchmarks(quick: bool = False) -> dict[str, Any]:
    """GA full strokes on the *report* split (medians over its strokes, 5 when quick), start
    points estimated, beside the skeleton walk and the disc baseline (margins are paired means)."""
    strokes, source = bench_strokes(5 if quick else 99, split="report")
    out = evaluate_strokes(strokes)
    out["stroke_source"] = source
    return out


_S = "report"
_START = "start points estimated from the stroke's shape"
_WALK_GA = "the GA started from the skeleton walk (its seed individual)"
FIGURES = Described(
    patterns=(
        ("stroke_walk_ga_iou", FigureSpec("median", "strokes", "stroke_n", "", _S, _WALK_GA)),
        ("stroke_walk_ga_margin_vs_disc", FigureSpec(
            "paired mean", "strokes", "stroke_n", "", _S,
            "the walk's GA: IoU minus the disc baseline's on the same stroke")),
        ("stroke_walk_ga_improved", FigureSpec("count", "strokes", "stroke_n", "", _S,
                                               "strokes the GA improved over its seed walk")),
        ("stroke_walk_ga_below_seed", FigureSpec("count", "strokes", "stroke_n", "", _S,
                                                 "strokes the GA returned below its seed walk")),
        ("stroke_walk_ga_gain", FigureSpec("median", "strokes", "stroke_n", "", _S,
                                           "IoU gained over the seed walk")),
        ("stroke_walk_ga_gain_mean", FigureSpec("mean", "strokes", "stroke_n", "", _S,
                                                "IoU gained over the seed walk")),
        ("stroke_walk_ga_seconds", FigureSpec("median", "strokes", "stroke_n", "s", _S,
                                              "skeleton walk + its GA per stroke")),
        ("stroke_walk_ga_seconds_max", FigureSpec("worst", "strokes", "stroke_n", "s", _S,
                                                  "skeleton walk + its GA per stroke")),
        ("stroke_iou", FigureSpec("median", "strokes", "stroke_n", "", _S,
                                  "with scratch_ga: the better of the GA and the walk's GA")),
        ("stroke_iou_min", FigureSpec("worst", "strokes", "stroke_n", "", _S,
                                      "with scratch_ga: the better of the GA and the walk's GA")),
        ("stroke_*margin_vs_disc", FigureSpec("paired mean", "strokes", "stroke_n", "", _S,
                                              "IoU minus the disc baseline's on the same stroke")),
        ("stroke_*_iou", FigureSpec("median", "strokes", "stroke_n", "", _S, _START)),
        ("stroke_ga_chosen", FigureSpec("count", "strokes", "stroke_n", "", _S,
                                        "strokes where the GA from scratch beat the walk's GA")),
        ("stroke_*seconds", FigureSpec("median", "strokes", "stroke_n", "s", _S,
                                       "GA + skeleton walk + the walk's GA per stroke")),
        ("stroke_*seconds_max", FigureSpec("worst", "strokes", "stroke_n", "s", _S,
                                           "GA + skeleton walk + the walk's GA per stroke")),
    ),
    info=("stroke_n", "stroke_template", "stroke_source"),
)
