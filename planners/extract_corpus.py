"""The extraction evaluation corpus, split into *tune* and *report* parts (see synthetic).

- ``tune``: the 80 characters of :data:`CORPUS` (KanjiVG), each rendered with varied line width
  (3–12 px), ends that overshoot or stop short of the stroke they meet, wobble and blur
  (:func:`planners.ground_truth.varied_kanji_drawing`, seed 1). Settings are chosen here only.
- ``report``: 87 other KanjiVG characters (:data:`REPORT_CHARS`), rendered the same way with
  another seed, plus, when ``hanzi-writer-data`` is present, Kai glyphs of further characters
  (:data:`KAI_CHARS`): a different source, filled brush outlines skeletonised by the extractor,
  with the dataset's stroke medians as ground truth. The figures quoted are these.

:func:`evaluate` scores an extractor against the ground truth: the fraction of true strokes
recovered whole by one extracted stroke, junction recall/precision and the median time,
beside the naive skeleton-graph baseline (one stroke per edge between branch points).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planners.extract import ExtractConfig, extract_plan, skeleton_strokes
from planners.ground_truth import (
    SyntheticDrawing,
    junction_recall,
    kanji_drawing,
    strokes_recovered,
    varied_kanji_drawing,
)

# 80 characters: simple to dense, crosses, T/Y/L joints, boxes, hooks and dots
CORPUS = (
    "一二三十土王田口日目木本中大天火水手人入八力刀小山川工上下千万丸口石右左"
    "正生出本米来東車画書金長門雨花見言話語道森林様薬鳥馬魚電学校線飛風曜議織"
)
TUNE_CHARS = CORPUS
# characters in none of the tune set: hooks, boxes, dense T/L joints, crossings
REPORT_CHARS = (
    "丁了子字月用九方才寸冬夕外多名回図国園円内肉同向両西要買貝現理球玉主住注柱往性情事争急"
    "思意愛感想兄光元先洗選達通週遠近返追建延庭店席度広底座京都府県市町村区北南春夏秋弓引弱強"
)
SPLIT_SEEDS = {"tune": 1, "report": 2}
# Kai glyphs (hanzi-writer-data, from the Arphic PL KaitiM fonts), none in the sets above
KAI_TUNE_CHARS = "永之也而不以其为我他你们这那有在是的和与及或又再但如果因所可能会把"
KAI_REPORT_CHARS = "被让给从到对于自己很还就只常已经没无非每各些点头身心知说问题时间年星期今明昨早晚前后里东高低长短少好坏新旧快慢"


def _extend_to_outline(med: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Run a median's two ends straight on to the edge of its stroke's outline."""
    out = [med]
    h, w = mask.shape
    for which in (0, -1):
        p = med[which]
        q = med[min(len(med) - 1, 1)] if which == 0 else med[max(0, len(med) - 2)]
        t = p - q
        n = float(np.linalg.norm(t))
        if n < 1e-9:
            continue
        t /= n
        ext = []
        for k in range(1, 200):
            r = p + t * k
            x, y = int(round(r[0])), int(round(r[1]))
            if not (0 <= x < w and 0 <= y < h) or not mask[y, x]:
                break
            ext.append(r)
        if ext:
            e = np.array(ext)
            out = [e[::-1], *out] if which == 0 else [*out, e]
    return np.vstack(out)


def kai_drawing(char: str, size: int = 580) -> SyntheticDrawing:
    """A Kai glyph: the union of its strokes' filled outlines (a real brush shape, widths
    varying along and between strokes); truth: the dataset's medians run on to each outline's
    ends, junctions where three or more arms meet (widths from each stroke's own outline)."""
    import cv2

    from planners.ground_truth import densify, true_junctions
    from planners.stroke_bench import hanzi_strokes

    parts = hanzi_strokes(char, size)
    ink = np.zeros((size, size), bool)
    meds, widths = [], []
    for mask, med in parts:
        ink |= mask
        dt = cv2.distanceTransform(np.pad(mask, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
        m = densify(_extend_to_outline(densify(med), mask))
        rc = np.clip(np.round(m[:, ::-1]).astype(int), 0, size - 1)
        v = dt[rc[:, 0], rc[:, 1]]
        widths.append(float(max(2.0, 2.0 * np.median(v[v > 0]))) if (v > 0).any() else 2.0)
        meds.append(m)
    width = float(np.median(widths))
    gray = np.where(ink, 0, 255).astype(np.uint8)
    sd = SyntheticDrawing(gray, meds, true_junctions(meds, width), width, name=f"{char} (Kai)")
    sd.stroke_widths = np.array(widths)
    return sd


@dataclass
class Score:
    recovered: float  # fraction of true strokes recovered whole
    junction_recall: float
    junction_precision: float
    median_ms: float  # per drawing: the best of ``repeats`` timings, median over drawings
    n_strokes: int
    n_junctions: int
    worst_ms: float = 0.0  # the slowest drawing's best-of-``repeats`` time
    n_drawings: int = 0


def corpus(chars: str = CORPUS, size: int = 580, width: float = 8.0) -> list[SyntheticDrawing]:
    seen = []
    for c in chars:
        if c not in seen:
            seen.append(c)
    return [kanji_drawing(c, size, width) for c in seen]


def split_corpus(split: str, size: int = 580, chars: str | None = None) -> list[SyntheticDrawing]:
    """The ``tune`` or ``report`` drawings (KanjiVG, varied renderings; see the module doc).

    Each character's rendering is drawn from its own generator (split seed, code point), so a
    subset of the characters renders the same as in the whole split.
    """
    if split not in SPLIT_SEEDS:
        raise ValueError(f"split: expected one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    chars = chars if chars is not None else (TUNE_CHARS if split == "tune" else REPORT_CHARS)
    seed = SPLIT_SEEDS[split]
    return [varied_kanji_drawing(c, np.random.default_rng([seed, ord(c)]), size)
            for c in dict.fromkeys(chars)]


def kai_corpus(split: str, size: int = 580, chars: str | None = None) -> list[SyntheticDrawing]:
    """The Kai glyphs of a split, or ``[]`` when hanzi-writer-data is not installed."""
    from planners.stroke_bench import hanzi_data_dir

    if split not in SPLIT_SEEDS:
        raise ValueError(f"split: expected one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    if hanzi_data_dir() is None:
        return []
    chars = chars if chars is not None else (KAI_TUNE_CHARS if split == "tune" else KAI_REPORT_CHARS)
    return [kai_drawing(c, size) for c in dict.fromkeys(chars)]


def evaluate(items: list[SyntheticDrawing], config: ExtractConfig | None = None,
             naive: bool = False, repeats: int = 1) -> Score:
    """Score :func:`extract_plan` (or the naive baseline) on ``items``."""
    rec, jr, jp, times = [], [], [], []
    n_true = n_j = n_found = 0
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
        r = strokes_recovered(sd.strokes, strokes, sd.stroke_widths if sd.stroke_widths is not None
                              else sd.width)
        rec.append(r)
        n_true += len(sd.strokes)
        n_j += len(sd.junctions)
        if not naive:
            a, b = junction_recall(sd.junctions, found, sd.width)
            jr.append(a * len(sd.junctions))
            jp.append(b * len(found))
            n_found += len(found)
    allrec = np.concatenate(rec) if rec else np.zeros(0)
    return Score(
        recovered=float(allrec.mean()) if allrec.size else 0.0,
        junction_recall=float(sum(jr) / max(1, n_j)) if jr else float("nan"),
        junction_precision=float(sum(jp) / n_found) if n_found else (1.0 if jp else float("nan")),
        median_ms=float(np.median(times)) if times else 0.0,
        worst_ms=float(np.max(times)) if times else 0.0,
        n_drawings=len(items),
        n_strokes=n_true, n_junctions=n_j,
    )
