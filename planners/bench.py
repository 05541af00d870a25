"""Benchmarks of the planners (``robodraw bench``): extraction speed and quality, order quality.

Figures (medians over repeats; ratios against an optimum computed in the same run):

Every figure is on a *report* split, never on the data its settings were chosen on.

- ``extract_ms_580`` / ``_worst``: median and worst extraction time of a 580 × 580 drawing
  (report split); ``plan_ms_580`` / ``_worst``: extraction and the ``best`` order together.
- ``extract_recovered_whole`` / ``..._theta10`` / ``naive_recovered_whole``: fraction of true
  strokes recovered whole by one extracted stroke at the default θ_thre, at the thesis's 10°,
  and for the naive skeleton graph; ``extract_junction_recall`` / ``_precision`` (pooled over
  drawings). "Whole" is strict: the one extracted stroke must not run on into other
  strokes. The report split (``planners.extract_corpus``), characters in no tune set: line
  drawings along hanzi-writer-data's medians with each stroke's brush width (1–3 mm) and ends
  run on past the strokes they meet, Kai glyph outlines (both when hanzi-writer-data is
  installed), and KanjiVG renderings (3–12 px lines, overshooting / short ends, wobble, blur);
  per source in ``extract_<source>_whole_recall_precision``.
- ``order_vs_optimum``: worst ratio, over ≥ 3 instances of ≥ 100 strokes, of the ``best``
  solver's pen-up travel to the LKH optimum (``elkai``; fixed stroke direction), on the
  report instances (the kick budget was chosen on :func:`order_instances` ``"tune"``);
  ``order_ce_vs_optimum`` the same for the thesis's CE (N = 1000, ρ = 0.05, α = 0.8, on the
  plain distance); ``order_greedy_vs_optimum`` the nearest-neighbour start.
- ``order_ms_200``: median time of the ``best`` solver on 200 strokes, at its default engine
  (``order_engine``: compiled where numba imports); ``order_ms_200_python`` the same for the
  Python reference engine (the same orders), timed in alternation with it.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from planners.order import OrderConfig, path_cost, solve_best, solve_ce
from planners.order_best import order_engine
from planners.order_travel import greedy_order
from robodraw_core.records import Described, FigureSpec

if TYPE_CHECKING:
    from planners.extract import ExtractConfig


def random_instance(n: int, rng: np.random.Generator,
                    size: float = 580.0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` directed strokes (start, end) of 5–60 px at random on a size × size sheet."""
    s = rng.uniform(0, size, (n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    length = rng.uniform(5, 60, n)
    e = s + np.stack([np.cos(ang), np.sin(ang)], axis=1) * length[:, None]
    return s, e


def kanji_sheet_instance(chars: str, cols: int = 5,
                         cell: float = 116.0) -> tuple[np.ndarray, np.ndarray]:
    """The true strokes of KanjiVG characters on a grid (calligraphy: direction fixed)."""
    from planners.ground_truth import kanji_strokes

    starts, ends = [], []
    for k, ch in enumerate(chars):
        ox, oy = (k % cols) * cell, (k // cols) * cell
        for s in kanji_strokes(ch, size=int(cell)):
            starts.append(s[0] + (ox, oy))
            ends.append(s[-1] + (ox, oy))
    return np.array(starts), np.array(ends)


def lkh_optimum(starts: np.ndarray, ends: np.ndarray, runs: int = 10) -> float:
    """LKH (via elkai) on the open-path ATSP with a free depot; plain distance."""
    import elkai

    n = len(starts)
    d = np.zeros((n + 1, n + 1))
    d[1:, 1:] = np.linalg.norm(ends[:, None, :] - starts[None, :, :], axis=2)
    np.fill_diagonal(d, 0.0)
    scale = 1000.0
    tour = elkai.DistanceMatrix(np.round(d * scale).astype(int).tolist()).solve_tsp(runs=runs)
    if tour[0] == tour[-1]:
        tour = tour[:-1]
    k = tour.index(0)
    order = np.array(tour[k + 1:] + tour[:k]) - 1
    return path_cost(starts, ends, order)


# The order solver's kick budget was chosen on these instances only ...
ORDER_TUNE_SEED, ORDER_TUNE_CHARS = 777, "日本語漢字書道筆墨紙硯山川海空雨雪花鳥風月"
# ... and is reported on these
ORDER_REPORT_SEED, ORDER_REPORT_CHARS = 20240611, "森林様薬鳥馬魚電学校線飛風曜議織語話道書"


def order_instances(split: str, quick: bool = False) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random pages of 100/150/200 strokes and a 20-character KanjiVG sheet, per split."""
    seed, chars = (ORDER_TUNE_SEED, ORDER_TUNE_CHARS) if split == "tune" else \
        (ORDER_REPORT_SEED, ORDER_REPORT_CHARS)
    rng = np.random.default_rng(seed)
    sizes = (100, 150, 200) if not quick else (100, 120, 150)
    inst = [random_instance(n, rng) for n in sizes]
    inst.append(kanji_sheet_instance(chars))
    return inst


def _order_figures(quick: bool) -> dict:
    """The ``best`` solver, the thesis's CE and the greedy start against the LKH optimum."""
    inst = order_instances("report", quick)
    out: dict = {}
    ratios, ce_ratios, greedy_ratios = [], [], []
    for k, (s, e) in enumerate(inst):
        opt = lkh_optimum(s, e, runs=3 if quick else 10)
        o, f = solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(k))
        ratios.append(path_cost(s, e, o, f) / opt)
        g = min(path_cost(s, e, *greedy_order(s, e, False, int(i))) for i in range(0, len(s), 10))
        greedy_ratios.append(g / opt)
        if not quick or k == 0:
            cfg = OrderConfig(ce_distance="plain", ce_max_iter=40 if quick else 300)
            oc, _ = solve_ce(s, e, np.random.default_rng(k), cfg)
            ce_ratios.append(path_cost(s, e, oc) / opt)
    out["order_vs_optimum"] = round(float(max(ratios)), 4)
    out["order_vs_optimum_mean"] = round(float(np.mean(ratios)), 4)
    out["order_instances"] = [len(s) for s, _ in inst]
    out["order_vs_optimum_per_instance"] = [round(float(r), 4) for r in ratios]
    out["order_ce_vs_optimum"] = round(float(np.mean(ce_ratios)), 4)
    out["order_ce_vs_optimum_worst"] = round(float(max(ce_ratios)), 4)
    out["order_ce_vs_optimum_per_instance"] = [round(float(r), 4) for r in ce_ratios]
    out["order_greedy_vs_optimum"] = round(float(np.mean(greedy_ratios)), 4)
    return out


def _order_timing(quick: bool) -> dict:
    """The ``best`` solver's time at its default engine: the slowest report instance, and 200
    strokes (median); beside it the Python reference engine on the same 200 strokes, timed in
    alternation with the default one (the same results: ``tests/test_order_kernel.py``)."""
    s, e = random_instance(20, np.random.default_rng(1))
    solve_best(s, e, allow_reverse=False)  # load the compiled search before any timing
    times = []
    for k, (s, e) in enumerate(order_instances("report", quick)):
        t0 = time.perf_counter()
        solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(k))
        times.append(time.perf_counter() - t0)
    s, e = random_instance(200, np.random.default_rng(7))
    tt, tp = [], []
    for r in range(3 if quick else 5):
        t0 = time.perf_counter()
        solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(r))
        tt.append(time.perf_counter() - t0)
        if r < _PYTHON_REPEATS[quick]:
            t0 = time.perf_counter()
            solve_best(s, e, allow_reverse=False, rng=np.random.default_rng(r), engine="python")
            tp.append(time.perf_counter() - t0)
    return {"order_best_seconds_max": round(float(max(times)), 3),
            "order_ms_200": round(float(np.median(tt)) * 1000, 1),
            "order_ms_200_python": round(float(np.median(tp)) * 1000, 1),
            "order_engine": order_engine()}


_PYTHON_REPEATS = {False: 3, True: 1}
"""Repeats of the Python engine's 200-stroke timing (about a second each), full and quick."""


def _extract_items(quick: bool) -> dict[str, list]:
    """The report split by source: line drawings along hanzi-writer-data's medians with brush
    widths, Kai glyph outlines, varied KanjiVG renderings (``planners.extract_corpus``)."""
    from planners.extract_corpus import (
        LINE_REPORT_CHARS,
        REPORT_CHARS,
        kai_corpus,
        line_corpus,
        split_corpus,
    )

    lines = line_corpus("report", chars=LINE_REPORT_CHARS[:16] if quick else None)
    kai = kai_corpus("report")
    kv = split_corpus("report", chars=REPORT_CHARS[:16] if quick else None)
    return {"lines": lines, "kai": kai[:8] if quick else kai, "kanjivg": kv}


def _learned_all() -> ExtractConfig:
    """Both learned parts of extraction: the corners and the pairing."""
    from planners.extract import ExtractConfig

    return ExtractConfig(corners="learned", pairing="learned")


def _extract_figures(quick: bool) -> dict:
    """Extraction quality on the *report* split (settings were chosen on *tune*,
    planners.extract_corpus)."""
    from planners.extract import ExtractConfig
    from planners.extract_corpus import evaluate

    parts = _extract_items(quick)
    items = [sd for part in parts.values() for sd in part]
    default = evaluate(items, ExtractConfig())
    learned = evaluate(items, ExtractConfig(pairing="learned"))
    both = evaluate(items, _learned_all())
    t10 = evaluate(items, ExtractConfig(theta_thre_deg=10.0, pairing="rules"))
    naive = evaluate(items, naive=True)
    out = {
        "extract_recovered_whole": round(default.recovered, 4),
        "extract_recovered_whole_learned": round(learned.recovered, 4),
        "extract_recovered_whole_learned_all": round(both.recovered, 4),
        "extract_recovered_whole_theta10": round(t10.recovered, 4),
        "naive_recovered_whole": round(naive.recovered, 4),
        "extract_junction_recall": round(default.junction_recall, 4),
        "extract_junction_precision": round(default.junction_precision, 4),
        "extract_junction_recall_learned_all": round(both.junction_recall, 4),
        "extract_junction_precision_learned_all": round(both.junction_precision, 4),
        "extract_split": "report",
        "extract_drawings": len(items),
        "extract_corpus": {"hanzi_lines": len(parts["lines"]), "kai_glyphs": len(parts["kai"]),
                           "kanjivg_varied": len(parts["kanjivg"]),
                           "true_strokes": default.n_strokes,
                           "true_junctions": default.n_junctions},
        "extract_true_strokes": default.n_strokes,
        "extract_true_junctions": default.n_junctions,
        "extract_theta_default_deg": ExtractConfig().theta_thre_deg,
        "extract_pairing_default": ExtractConfig().pairing,
    }
    for name, part in parts.items():
        if part:
            sc = evaluate(part, ExtractConfig())
            out[f"extract_{name}_whole_recall_precision"] = [
                round(sc.recovered, 4), round(sc.junction_recall, 4),
                round(sc.junction_precision, 4)]
            out[f"extract_{name}_whole_learned"] = round(
                evaluate(part, ExtractConfig(pairing="learned")).recovered, 4)
            out[f"extract_{name}_whole_learned_all"] = round(
                evaluate(part, _learned_all()).recovered, 4)
    return out


def _extract_timing(quick: bool) -> dict:
    """Extraction alone, and extraction + the ``best`` order (what ``robodraw plan`` does),
    per drawing of the report split: median and worst."""
    from planners.extract import ExtractConfig, extract_plan
    from planners.extract_corpus import evaluate
    from planners.order import order_strokes

    items = [sd for part in _extract_items(quick).values() for sd in part]
    sc = evaluate(items, ExtractConfig(), repeats=1 if quick else 3)
    plan_ms = []
    for sd in items:
        d = sd.drawing()
        best = np.inf
        for _ in range(1 if quick else 2):
            t0 = time.perf_counter()
            plan = extract_plan(d)
            order_strokes(plan, method="best", allow_reverse=True, rng=np.random.default_rng(0))
            best = min(best, time.perf_counter() - t0)
        plan_ms.append(best * 1000)
    return {"extract_ms_580": round(sc.median_ms, 2), "extract_ms_580_worst": round(sc.worst_ms, 2),
            "extract_timed_drawings": sc.n_drawings,
            "plan_ms_580": round(float(np.median(plan_ms)), 2),
            "plan_ms_580_worst": round(float(np.max(plan_ms)), 2)}


def run_quality(quick: bool = False) -> dict:
    """The planners' figures that are not timings (they may run beside other suites)."""
    out = _extract_figures(quick)
    out.update(_order_figures(quick))
    return out


def run_timing(quick: bool = False) -> dict:
    """The planners' timings (run with nothing else on the machine)."""
    out = _extract_timing(quick)
    out.update(_order_timing(quick))
    return out


def run_benchmarks(quick: bool = False) -> dict:
    out = run_quality(quick)
    out.update(run_timing(quick))
    return out


_REPORT = "report"
_SOURCE_COUNT = {"lines": "hanzi_lines", "kai": "kai_glyphs", "kanjivg": "kanjivg_varied"}


def _source_drawings(key: str, figures: dict) -> int | None:
    """The drawings of the source a per-source figure (``extract_<source>_...``) is on."""
    name = _SOURCE_COUNT.get(key.split("_")[1])
    return figures.get("extract_corpus", {}).get(name) if name else None


FIGURES = Described(
    patterns=(
        ("extract_ms_580", FigureSpec("median", "drawings", "extract_timed_drawings", "ms", _REPORT,
                                      "each drawing's time is the best of 3 runs")),
        ("extract_ms_580_worst", FigureSpec("worst", "drawings", "extract_timed_drawings", "ms",
                                            _REPORT, "each drawing's time is the best of 3 runs")),
        ("plan_ms_580", FigureSpec("median", "drawings", "extract_timed_drawings", "ms", _REPORT,
                                   "extraction + best order, each the best of 2 runs")),
        ("plan_ms_580_worst", FigureSpec("worst", "drawings", "extract_timed_drawings", "ms",
                                         _REPORT, "extraction + best order, each the best of 2 runs")),
        ("extract_recovered_whole*", FigureSpec("fraction", "true strokes",
                                                "extract_true_strokes", "", _REPORT,
                                                "of the true strokes, recovered by one extracted stroke")),
        ("naive_recovered_whole", FigureSpec("fraction", "true strokes", "extract_true_strokes",
                                             "", _REPORT, "the naive skeleton graph")),
        ("extract_junction_*", FigureSpec("fraction", "true junctions", "extract_true_junctions",
                                          "", _REPORT, "pooled over drawings")),
        ("extract_*_whole_recall_precision", FigureSpec("fraction", "drawings", _source_drawings,
                                                        "", _REPORT,
                                                        "whole, junction recall, precision")),
        ("extract_*_whole_learned", FigureSpec("fraction", "drawings", _source_drawings, "",
                                               _REPORT, "whole, the learned pairing")),
        ("extract_*_whole_learned_all", FigureSpec("fraction", "drawings", _source_drawings, "",
                                                   _REPORT,
                                                   "whole, the learned corners and pairing")),
        ("order_vs_optimum", FigureSpec("worst", "instances", "order_instances", "x", _REPORT,
                                        "pen-up travel over the LKH optimum")),
        ("order_vs_optimum_mean", FigureSpec("mean", "instances", "order_instances", "x", _REPORT,
                                             "pen-up travel over the LKH optimum")),
        ("order_*_per_instance", FigureSpec("ratio", "instances", "order_instances", "x", _REPORT)),
        ("order_ce_vs_optimum", FigureSpec("mean", "instances", "order_ce_vs_optimum_per_instance",
                                           "x", _REPORT, "the thesis's CE (N 1000, rho 0.05, alpha 0.8)")),
        ("order_ce_vs_optimum_worst", FigureSpec("worst", "instances",
                                                 "order_ce_vs_optimum_per_instance", "x", _REPORT,
                                                 "the thesis's CE (N 1000, rho 0.05, alpha 0.8)")),
        ("order_greedy_vs_optimum", FigureSpec("mean", "instances", "order_instances", "x", _REPORT,
                                               "the nearest-neighbour start")),
        ("order_best_seconds_max", FigureSpec("worst", "instances", 4, "s", _REPORT)),
        ("order_ms_200", FigureSpec("median", "repeats", (5, 3), "ms", None, "200 random strokes")),
        ("order_ms_200_python", FigureSpec("median", "repeats", (3, 1), "ms", None,
                                           "200 random strokes, the Python reference engine")),
    ),
    info=("extract_split", "extract_corpus", "extract_theta_default_deg",
          "extract_pairing_default", "extract_drawings",
          "extract_timed_drawings", "order_instances", "extract_true_*", "order_engine"),
)
