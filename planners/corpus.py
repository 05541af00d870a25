"""The extraction evaluation corpus: KanjiVG characters rendered at 580 × 580 (see synthetic).

:func:`evaluate` scores an extractor against the ground truth: the fraction of true strokes
recovered whole by one extracted stroke, junction recall/precision and the median time,
beside the naive skeleton-graph baseline (one stroke per edge between branch points).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planners.extract import ExtractConfig, extract_plan, skeleton_strokes
from planners.synthetic import SyntheticDrawing, junction_recall, kanji_drawing, strokes_recovered

# 80 characters: simple to dense, crosses, T/Y/L joints, boxes, hooks and dots
CORPUS = (
    "一二三十土王田口日目木本中大天火水手人入八力刀小山川工上下千万丸口石右左"
    "正生出本米来東車画書金長門雨花見言話語道森林様薬鳥馬魚電学校線飛風曜議織"
)


@dataclass
class Score:
    recovered: float  # fraction of true strokes recovered whole
    junction_recall: float
    junction_precision: float
    median_ms: float
    n_strokes: int
    n_junctions: int


def corpus(chars: str = CORPUS, size: int = 580, width: float = 8.0) -> list[SyntheticDrawing]:
    seen = []
    for c in chars:
        if c not in seen:
            seen.append(c)
    return [kanji_drawing(c, size, width) for c in seen]


def evaluate(items: list[SyntheticDrawing], config: ExtractConfig | None = None,
             naive: bool = False, repeats: int = 1) -> Score:
    """Score :func:`extract_plan` (or the naive baseline) on ``items``."""
    rec, jr, jp, times = [], [], [], []
    n_true = n_j = 0
    for sd in items:
        d = sd.drawing()
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            if naive:
                strokes = skeleton_strokes(d, config)
                found = np.zeros((0, 2))
            else:
                plan = extract_plan(d, config)
                strokes = [s.points for s in plan.strokes]
                found = np.array([j.xy for j in plan.junctions if j.kind == "junction"])
            best = min(best, time.perf_counter() - t0)
        times.append(best * 1000)
        r = strokes_recovered(sd.strokes, strokes, sd.width)
        rec.append(r)
        n_true += len(sd.strokes)
        n_j += len(sd.junctions)
        if not naive:
            a, b = junction_recall(sd.junctions, found, sd.width)
            jr.append(a * len(sd.junctions))
            jp.append(b)
    allrec = np.concatenate(rec) if rec else np.zeros(0)
    return Score(
        recovered=float(allrec.mean()) if allrec.size else 0.0,
        junction_recall=float(sum(jr) / max(1, n_j)) if jr else float("nan"),
        junction_precision=float(np.mean(jp)) if jp else float("nan"),
        median_ms=float(np.median(times)) if times else 0.0,
        n_strokes=n_true, n_junctions=n_j,
    )
