"""The README's figure tables, rendered from the committed records (``robodraw figures``).

A table sits in the README between ``<!-- figures:NAME -->`` and ``<!-- /figures:NAME -->``;
:data:`TABLES` maps each NAME to the function that renders it from the records under
``docs/`` (``docs/figures/*.json``: benchmark and evaluation records; ``docs/fits/*.json``:
fits). Every row names its statistic and n, taken from the record, so a reader never has to
reconstruct from code what a number is; ``--check`` fails when the README's text differs from
what the records render, so a figure changes only through a new record.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robodraw_core.errors import InputError

MARK = re.compile(r"(<!-- figures:(?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)(<!-- /figures:(?P=name) -->)",
                  re.S)


class Records:
    """The committed records under ``root`` (``docs/``), by name: ``figures/bench_sim``."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self._cache: dict[str, Any] = {}

    def __call__(self, name: str) -> Any:
        if name not in self._cache:
            path = self.root / f"{name}.json"
            try:
                self._cache[name] = json.loads(path.read_text(encoding="utf-8"))
            except FileNotFoundError:
                raise InputError(f"{path}: the record a README table quotes is missing") from None
            except (OSError, ValueError) as exc:
                raise InputError(f"{path}: not a readable JSON record ({exc})") from None
        return self._cache[name]

    def figure(self, suite: str, key: str) -> dict[str, Any]:
        rec = self(f"figures/bench_{suite}")
        try:
            return rec["figures"][key]
        except KeyError:
            raise InputError(f"{self.root}/figures/bench_{suite}.json: no figure {key!r}") from None


# -- cells ----------------------------------------------------------------------------------

def num(v: float, digits: int) -> str:
    """A number with a real minus sign."""
    return f"{v:.{digits}f}".replace("-", "−")


def value(f: dict[str, Any], digits: int = 3) -> str:
    v = f["value"]
    unit = f.get("unit") or ""
    if isinstance(v, list) and v and all(isinstance(x, (int, float)) for x in v):
        s = " / ".join(num(float(x), digits) for x in v)
    else:
        s = num(v, digits) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
    noise = f" ±{f['noise'] / 2:.0%}" if unit == "x" and f.get("noise") else ""
    return s + ("" if unit in ("", "x") else f" {unit}") + ("×" if unit == "x" else "") + noise


def timed(f: dict[str, Any], digits: int = 1) -> str:
    """A timing as the README quotes it: the ratio to the reference first, the time after, and
    the spread over the record's runs where it has several."""
    spread = f.get("noise_per_reference", f.get("noise"))
    noise = f" ±{spread / 2:.0%}" if spread is not None else ""
    return f"{f['per_reference']:.3g} × ref{noise} ({value(f, digits)})"


def stat(*figs: dict[str, Any]) -> str:
    """The statistic and n of one or more figures (one when they share them)."""
    groups: dict[tuple, list[str]] = {}  # figures sharing n and note: "median / worst, n = …"
    for f in figs:
        key = (f.get("n"), f.get("n_of"), f.get("note"))
        if f["statistic"] not in groups.setdefault(key, []):
            groups[key].append(f["statistic"])
    parts = []
    for (n, n_of, note), stats in groups.items():
        s = " / ".join(stats) + (f", n = {n} {n_of}" if n is not None else "")
        parts.append(s + (f" ({note})" if note else ""))
    return "; ".join(parts)


def ci_cell(summary: dict[str, Any], key: str, digits: int) -> str:
    """``v [lo, hi]`` from a summary entry ``{"value", "ci"}`` (or a bare value)."""
    e = summary.get(key)
    if e is None or (isinstance(e, dict) and e.get("value") is None):
        return "—"
    if not isinstance(e, dict):
        return num(float(e), digits)
    ci = e.get("ci")
    band = f" [{num(ci[0], digits)}, {num(ci[1], digits)}]" if ci else ""
    return num(float(e["value"]), digits) + band


def table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
            *("| " + " | ".join(r) + " |" for r in rows)]


def provenance_line(rec: dict[str, Any], name: str) -> str:
    m = rec.get("machine", {})
    commit = (rec.get("commit") or "?")[:7]
    load = m.get("load_average_at_start")
    return (f"`docs/{name}.json`: `{rec.get('command', '?')}` at {commit}, {rec.get('date', '?')[:10]}, "
            f"{m.get('cpu', '?')} × {m.get('cores', '?')} cores, load {load} at the start")


# -- the tables -----------------------------------------------------------------------------

Row = tuple[str, str, tuple[str, ...], str, str]  # what, suite, keys, how, target

BENCH_ROWS: tuple[Row, ...] = (
    ("stroke extraction, 580 × 580, report split", "planners.timing",
     ("extract_ms_580", "extract_ms_580_worst"), "time", "≤ 100 ms median, ≤ 500 ms worst"),
    ("… extraction and the `best` order together (`robodraw plan`), same drawings",
     "planners.timing", ("plan_ms_580", "plan_ms_580_worst"), "time", ""),
    ("true strokes recovered whole (by one stroke that runs into no other), report split: "
     "the corners and the pairing learned on characters (`--corners learned --pairing "
     "learned`) / the learned pairing alone / default (the corner rules, the angle rule, "
     "θ = 45°) / thesis θ = 10° / naive skeleton graph",
     "planners.quality", ("extract_recovered_whole_learned_all",
                          "extract_recovered_whole_learned", "extract_recovered_whole",
                          "extract_recovered_whole_theta10", "naive_recovered_whole"), "value",
     "≥ 0.92"),
    ("junction recall / precision, report split: default / learned corners and pairing",
     "planners.quality", ("extract_junction_recall", "extract_junction_precision",
                          "extract_junction_recall_learned_all",
                          "extract_junction_precision_learned_all"), "value",
     "≥ 0.95 / ≥ 0.95"),
    ("… per source: line drawings along hanzi-writer medians, brush widths 1–3 mm (whole, "
     "recall, precision; whole with the learned pairing; with the learned corners and "
     "pairing)", "planners.quality",
     ("extract_lines_whole_recall_precision", "extract_lines_whole_learned",
      "extract_lines_whole_learned_all"), "value", ""),
    ("… Kai glyph outlines", "planners.quality",
     ("extract_kai_whole_recall_precision", "extract_kai_whole_learned",
      "extract_kai_whole_learned_all"), "value", ""),
    ("… KanjiVG, the tune split's rendering, other characters", "planners.quality",
     ("extract_kanjivg_whole_recall_precision", "extract_kanjivg_whole_learned",
      "extract_kanjivg_whole_learned_all"), "value", ""),
    ("stroke order vs the LKH optimum, report instances of {order_instances} strokes (kick "
     "budget 16 × strokes, deterministic)", "planners.quality", ("order_vs_optimum",), "value", "≤ 1.02"),
    ("… the thesis's CE, same instances", "planners.quality",
     ("order_ce_vs_optimum", "order_ce_vs_optimum_worst"), "value", ""),
    ("… the order solver's time, 200 strokes", "planners.timing", ("order_ms_200",), "time", "≤ 1 s"),
    ("… the same search in the Python reference engine (the same orders), alternated", "planners.timing",
     ("order_ms_200_python",), "time", ""),
    ("rectification, dense drawing, ECC on the content from ±20 px corners", "vision",
     ("rectify_corner_err_px", "rectify_corner_err_px_worst"), "value", "≤ 0.15 / 0.5 px"),
    ("… its time", "vision", ("rectify_ms_580",), "time", "≤ 0.5 s"),
    ("homography refinement by the project's GA (the thesis's §4.3 with extra stages)", "vision",
     ("ga_cost_ratio", "ga_cost_ratio_worst"), "value", "≤ 0.1 final / initial objective"),
    ("… the thesis's GA configuration, one run", "vision", ("ga_thesis_single_run_cost_ratio",),
     "value", ""),
    ("… the project's GA, time", "vision", ("ga_seconds_580",), "time", "≤ 5 s"),
    ("sim execution, 30 strokes, fast surrogate + camera", "sim", ("sim_execute_ms",), "time",
     "≤ 50 ms"),
    ("sim execution, bundled pavilion, the tuft (compiled engine) + camera", "sim",
     ("sim_pavilion_tuft_ms",), "time", "≤ 300 ms"),
    ("… the same tuft stepped by pymunk over the compiled engine, same plan and ink (CPU time)",
     "sim", ("sim_pavilion_pymunk_over_compiled",), "value", ""),
    ("… the tuft over the surrogate, same plan (CPU time)", "sim",
     ("sim_pavilion_tuft_over_fast",), "value", ""),
    ("env steps/s, `DrawTrain-v0` (192 px, surrogate, no camera)", "env",
     ("env_steps_per_s_train",), "time", "≥ 100 steps/s"),
    ("env steps/s, `DrawFull-v0` (580 px, tuft, camera, full vision pipeline)", "env",
     ("env_steps_per_s_full",), "time", "≥ 10 steps/s"),
    ("… `DrawFull-v0` in two worker processes (the machine's 2 cores), resets included", "env",
     ("env_steps_per_s_full_vec2",), "time", "≥ 10 steps/s"),
    ("… `DrawFull-v0` over `DrawTrain-v0`, same run", "env", ("env_full_over_train",), "value", ""),
    ("assessment of one execution, bundled pavilion: thesis / with the per-stroke measures",
     "env", ("assess_ms_thesis", "assess_ms_faithful"), "time", ""),
    ("stroke planner (default): the GA started from the skeleton walk (its seed individual), "
     "report Kai strokes: IoU",
     "stroke", ("stroke_walk_ga_iou",), "value", ""),
    ("… its IoU over the disc baseline's, same strokes", "stroke",
     ("stroke_walk_ga_margin_vs_disc",), "value", "≥ +0.01"),
    ("… strokes it improved over its seed walk / returned below it", "stroke",
     ("stroke_walk_ga_improved", "stroke_walk_ga_below_seed"), "value", "never below"),
    ("… IoU gained over the seed walk", "stroke",
     ("stroke_walk_ga_gain", "stroke_walk_ga_gain_mean"), "value", ""),
    ("… the walk and its GA, time per stroke", "stroke",
     ("stroke_walk_ga_seconds", "stroke_walk_ga_seconds_max"), "time", "≤ 10 s"),
    ("with `scratch_ga`: the better of the GA from scratch and the walk's GA: IoU", "stroke",
     ("stroke_iou",), "value", ""),
    ("… its IoU over the disc baseline's, same strokes", "stroke", ("stroke_margin_vs_disc",),
     "value", "≥ +0.01"),
    ("… the disc baseline / the GA alone", "stroke",
     ("stroke_disc_baseline_iou", "stroke_ga_iou"), "value", ""),
    ("… strokes where the GA from scratch beat the walk's GA", "stroke", ("stroke_ga_chosen",),
     "value", ""),
    ("… its time per stroke (both GAs and the walk)", "stroke",
     ("stroke_seconds", "stroke_seconds_max"), "time", ""),
    ("hardware: tiger, 3 executions, example profile, emulated grblHAL at real timing: complete / "
     "timeouts", "hardware", ("hardware_tiger_executions_complete", "hardware_tiger_timeouts"),
     "value", "all complete, 0 timeouts"),
    ("… `ok` to `M2` after it was sent (s, emulated motion still queued)", "hardware",
     ("hardware_tiger_m2_ok_latency_s_median",), "value", ""),
    ("G-code streaming over a real pseudo-terminal, ok-acknowledged", "hardware",
     ("hardware_stream_lines_per_s_pty_ack",), "time", ""),
)


class _Settings(dict):
    """``{key}`` in a row's text: that figure of the suite's record (a list as its range)."""

    def __init__(self, rec: Records, suite: str) -> None:
        super().__init__()
        self.rec, self.suite = rec, suite

    def __missing__(self, key: str) -> str:
        v = self.rec.figure(self.suite, key)["value"]
        return f"{min(v)}–{max(v)}" if isinstance(v, list) else str(v)


def _digits(v: Any) -> int:
    if isinstance(v, list) and any(isinstance(x, float) for x in v):
        return 3  # a list of fractions (whole, recall, precision)
    if isinstance(v, int) or not isinstance(v, float):
        return 0
    return 3 if abs(v) < 10 else 1


def _bench_cell(figs: list[dict[str, Any]], how: str) -> str:
    if how == "time":
        return " / ".join(timed(f, 2 if f["value"] < 10 else 1) for f in figs)
    return " / ".join(value(f, _digits(f["value"])) for f in figs)


def bench_table(rec: Records) -> list[str]:
    rows = []
    for what, suite, keys, how, target in BENCH_ROWS:
        figs = [rec.figure(suite, k) for k in keys]
        rows.append([what.format_map(_Settings(rec, suite)), stat(*figs), _bench_cell(figs, how),
                     target])
    suites = sorted({r[1] for r in BENCH_ROWS})
    lines = table(["what", "statistic, n", "figure", "target"], rows)
    lines += ["", "Timings are × the reference workload (`robodraw_core.records.reference_ms`: "
              "fixed Python and numpy work, timed before and after each suite), the absolute "
              "time in brackets; rates are per reference workload; ± is half the spread of the "
              "ratio over the suite's runs where it ran several (each run over the reference "
              "timed around it). Records, one per suite, `docs/figures/bench_*.json`:"]
    by_run: dict[str, list[str]] = {}
    for s in suites:
        r = rec(f"figures/bench_{s}")
        key = provenance_line(r, "figures/bench_SUITE").split(": ", 1)[1]
        ref = r.get("reference")
        runs = "" if r.get("runs", 1) == 1 else f", {r['runs']} runs"
        note = s + (f" (reference {ref['reference_ms']:.0f} ms, drift over the suite "
                    f"{ref.get('drift', r.get('reference_drift', 0.0)):+.0%}{runs})" if ref else "")
        by_run.setdefault(key, []).append(note)
    for key, names in by_run.items():
        lines.append(f"- {', '.join(names)}: {key}.")
    timed = [t for s in suites for t in (rec(f"figures/bench_{s}").get("reference") or {})
             .get("timed_ms", [])]
    if timed:
        lines += ["", f"Across these records the reference workload took {min(timed):.0f}–"
                      f"{max(timed):.0f} ms ({len(timed)} timings): the machine's speed drifts "
                      "within minutes, faster than a reference timed around a run can follow, so "
                      "a timing here holds to its ± and no closer (a row without ± ran once: expect "
                      "the others' spread); the figures that are not "
                      "timings are exact (a rerun of the record's command gives the same value)."]
    return lines


VPYPE = "figures/order_vs_vpype"


def vpype_table(rec: Records) -> list[str]:
    doc = rec(VPYPE)
    rows = [[str(r["strokes"]), f"{r['robodraw_px']:.0f}", f"{r['vpype_greedy_px']:.0f}",
             f"{r['vpype_2opt_px']:.0f}", f"{r['robodraw_vs_vpype_2opt']:.3f}",
             f"{r['robodraw_s']:.2f} / {r['vpype_2opt_s']:.2f}"] for r in doc["rows"]]
    return table(["report instance (strokes)", "robodraw `best` pen-up travel (px)",
                  "vpype `linesort`", "vpype `linesort --two-opt`", "robodraw / vpype 2-opt",
                  "time robodraw / vpype 2-opt (s, median of 3)"], rows) + [
        "", f"{doc['n']} {doc['n_of']}, vpype {doc['vpype']}; record "
            f"{provenance_line(doc, VPYPE)}."]


CASES = (("plain sheet, execution = target", "plain_same"),
         ("… the same, no corners given (outline found)", "plain_same_no_clicks"),
         ("… ECC on the drawing alone (`--method ecc`)", "plain_same_content_ecc"),
         ("plain sheet, execution unlike target (×0.5, ×2 wide, broken, ends ±5 px, offset 1–3 px)",
          "plain_unlike"),
         ("plain sheet, lens k1 = −0.05, undistorted first", "plain_distorted"),
         ("cluttered desk: light table, shadow, edges wavy ±0.35 px, a pen across an edge",
          "plain_cluttered"),
         ("… the same, no corners given", "plain_cluttered_no_clicks"))


def rectify_table(rec: Records) -> list[str]:
    rows = []
    for what, key in CASES:
        f = lambda s, k=key: rec.figure("vision", f"{k}{s}")  # noqa: E731
        ref = f("_refused")
        refused = f"{ref['value']} / {ref['n']}"
        if key == "plain_distorted":
            raw = rec.figure("vision", "plain_distorted_raw_refused")
            refused += f" ({raw['value']} / {raw['n']} refused without undistorting)"
        rows.append([what, f"median / worst of {f('_corner_err_px')['n']} views",
                     f"{value(f('_corner_err_px'), 3)} / {value(f('_corner_err_px_worst'), 3)}",
                     f"{value(f('_ink_err_px'), 3)} / {value(f('_ink_err_px_worst'), 3)}",
                     refused, timed(f("_ms"), 0)])
    m = rec.figure("vision", "rectify_markers_corner_err_px")
    mw = rec.figure("vision", "rectify_markers_corner_err_px_worst")
    rows.append(["marked sheet (markers + crosses), dense drawing, error at the drawing's corners",
                 f"median / worst of {m['n']} views", f"{value(m, 3)} / {value(mw, 3)}", "", "",
                 timed(rec.figure("vision", "rectify_markers_ms_580"), 0)])
    r = rec("figures/bench_vision")
    return table(["case", "statistic, n", "sheet corners", "over the ink", "refused", "time (median)"],
                 rows) + ["", f"Record {provenance_line(r, 'figures/bench_vision')}."]


# -- policy comparisons ---------------------------------------------------------------------

POLICY_NAMES = {"rule": "rule (thesis: −0.3 mm, 3 px)", "rule-tuned": "rule, tuned",
                "proportional": "proportional", "proportional-tuned": "proportional, tuned",
                "ilc": "ILC", "learned": "**learned**",
                "residual": "**learned residual on ILC**",
                "residual_dl": "**learned Δl-gain residual on the slot model**",
                "residual_fe": "**learned free-end residual on the slot model**"}


def _split_name(name: str) -> tuple[str, str]:
    """``"rule [z_start=calibrated]"`` → (policy, start)."""
    m = re.match(r"(?P<p>[^\[]+?)\s*(\[(?P<kw>.*)\])?$", name)
    assert m is not None
    kw = m.group("kw") or ""
    start = "calibrated" if "calibrated" in kw else "z = 0"
    return m.group("p"), start


def _bold_best(rows: list[list[str]], groups: list[str], col: int, best: Callable) -> None:
    """Bold the best value of column ``col`` within each group (ties all bold)."""
    for g in set(groups):
        idx = [i for i, gg in enumerate(groups) if gg == g and rows[i][col] != "—"]
        if len(idx) < 2:  # a group of one has no best
            continue
        vals = [float(rows[i][col].split()[0].replace("−", "-")) for i in idx]
        b = best(vals)
        for i, v in zip(idx, vals):
            if v == b:
                head, _, tail = rows[i][col].partition(" ")
                rows[i][col] = f"**{head}** {tail}".strip()


def correctors_192_table(rec: Records) -> list[str]:
    doc = rec("figures/correctors_test_192")
    n = doc["episodes"]
    rows, groups = [], []
    for s in doc["summaries"]:
        pol, start = _split_name(s["name"])
        rows.append([start, POLICY_NAMES.get(pol, pol), str(n), ci_cell(s, "success_rate", 2),
                     ci_cell(s, "median_iterations", 1), ci_cell(s, "mean_final_f1", 3),
                     ci_cell(s, "mean_final_f1_tolerant", 3), ci_cell(s, "mean_ink_outside", 2)])
        groups.append(start)
    _bold_best(rows, groups, 3, max)
    _bold_best(rows, groups, 4, min)
    _bold_best(rows, groups, 5, max)
    head = ["start", "policy", "episodes", "success (Wilson 95 % CI)",
            "median executions (accepted; bootstrap CI)", "mean final F1 (CI)",
            "mean F1 within 0.3 mm (CI)", "mean ink outside the target (CI)"]
    return table(head, rows) + ["", f"Record `docs/figures/correctors_test_192.json` "
                                    f"({doc['what'].split(';')[0]}): `{doc['run']['command']}`."]


#: (task, record): the 580 px table; a thesis-task record's compare run holds every policy,
#: the learned residual on the slot model included
LEARNED_580 = (("thesis, z = 0", "figures/learned_test_580"),
               ("thesis, calibrated", "figures/learned_test_580_calibrated"),
               ("thesis, z = 0, `DrawFull-v0`", "figures/learned_test_580_full"),
               ("faithful (`DrawFaithful-v0`)", "figures/learned_test_580_faithful"),
               ("faithful, residual on ILC", "figures/residual_test_580_faithful"))
#: later runs on the same seeds that add one policy: only that policy's row is shown, in the
#: group of the task it ran (the other policies' rows repeat those above, figure for figure)
LEARNED_580_ADDED = (("thesis, z = 0", "figures/residual_dl_test_580"),
                     ("thesis, z = 0", "figures/residual_fe_test_580"),
                     ("thesis, calibrated", "figures/residual_dl_test_580_calibrated"),
                     ("thesis, calibrated", "figures/residual_fe_test_580_calibrated"),
                     ("thesis, z = 0, `DrawFull-v0`", "figures/residual_dl_test_580_full"),
                     ("thesis, z = 0, `DrawFull-v0`", "figures/residual_fe_test_580_full"))
#: the paired table: each record's policy against the others of its run
LEARNED_PAIRED = (("thesis, z = 0", "figures/residual_fe_test_580"),
                  ("thesis, z = 0", "figures/residual_dl_test_580"),
                  ("thesis, z = 0", "figures/residual_slot_test_580"), LEARNED_580[0],
                  ("thesis, calibrated", "figures/residual_fe_test_580_calibrated"),
                  ("thesis, calibrated", "figures/residual_dl_test_580_calibrated"),
                  ("thesis, calibrated", "figures/residual_slot_test_580_calibrated"),
                  LEARNED_580[1],
                  ("thesis, z = 0, `DrawFull-v0`", "figures/residual_fe_test_580_full"),
                  ("thesis, z = 0, `DrawFull-v0`", "figures/residual_dl_test_580_full"),
                  ("thesis, z = 0, `DrawFull-v0`", "figures/residual_slot_test_580_full"),
                  *LEARNED_580[2:])


def _policy_name(pol: str, task: str) -> str:
    """The table name of a compare run's policy: "residual" is on the slot model in the
    thesis-task runs and on ILC in the faithful ones."""
    if pol == "residual" and task.startswith("thesis"):
        return "**learned residual on the slot model**"
    return POLICY_NAMES.get(pol, pol)


def learned_580_table(rec: Records) -> list[str]:
    rows, groups, cmds = [], [], []
    added = {task: [] for task, _ in LEARNED_580}
    for task, name in LEARNED_580_ADDED:
        added[task].append(name)
    for task, name in LEARNED_580:
        for rname in (name, *added[task]):
            doc = rec(rname)
            for s in doc["summaries"]:
                pol = s["name"].split(" [")[0]
                if rname != name and pol != doc["policy"]:
                    continue
                rows.append([task, _policy_name(pol, task), str(doc["episodes"]),
                             ci_cell(s, "success_rate", 2), ci_cell(s, "median_iterations", 1),
                             ci_cell(s, "mean_final_f1", 3), ci_cell(s, "faithful_rate", 2)])
                groups.append(task)
            cmds.append(f"- {task}: `docs/{rname}.json`, `{doc['run']['command']}`")
    _bold_best(rows, groups, 3, max)
    _bold_best(rows, groups, 4, min)
    _bold_best(rows, groups, 5, max)
    head = ["task / start", "policy", "episodes", "success (Wilson 95 % CI)",
            "median executions (accepted; bootstrap CI)", "mean final F1 (CI)",
            "faithful (fraction, CI)"]
    return table(head, rows) + ["", "Records (summaries and paired differences written by "
                                    "`benchmarks/paired_report.py` from each `compare.json`):",
                                *cmds]


PAIRED_COLUMNS = (("success_rate", "success", 3), ("mean_iterations", "executions (mean)", 2),
                  ("median_iterations_all", "executions (median)", 1),
                  ("mean_final_f1", "final F1 (mean)", 3))


def _diff(d: dict[str, Any] | None, digits: int) -> str:
    if d is None:
        return "—"
    sign = lambda v: ("+" if v > 0 else "") + num(v, digits)  # noqa: E731
    cell = f"{sign(d['difference'])} [{sign(d['ci'][0])}, {sign(d['ci'][1])}]"
    return f"**{cell}**" if d["excludes_zero"] else cell


def learned_paired_table(rec: Records) -> list[str]:
    rows, shown = [], set()
    for task, name in LEARNED_PAIRED:
        doc = rec(name)
        for a in doc.get("against", []):
            pair = (task, frozenset((doc["policy"], a["other"])))
            if pair in shown:  # a − b already given as b − a
                continue
            shown.add(pair)
            n = next(iter(a["differences"].values()))["episodes"]
            me = _policy_name(doc["policy"], task).strip("*")
            rows.append([task, f"{me} − {_policy_name(a['other'], task).strip('*')}",
                         str(n), *(_diff(a["differences"].get(k), d) for k, _, d in PAIRED_COLUMNS)])
    return table(["task / start", "difference", "paired episodes",
                  *(f"{h} (95 % CI)" for _, h, _ in PAIRED_COLUMNS)], rows) + [
        "", "Paired over the same seeds: the difference of the two policies' figure, episode by "
            "episode, with a bootstrap over seeds (`agents.evaluation.stats.paired_difference`); "
            "bold where the CI excludes zero. Records as above (`against`)."]


FAITHFUL_COLUMNS = (("success_rate", "success (Wilson 95 % CI)", 3),
                    ("median_iterations", "median exec. (accepted)", 1),
                    ("mean_final_f1_tolerant", "mean F1 (0.3 mm)", 3),
                    ("mean_final_f1", "mean F1 (strict)", 3),
                    ("mean_end_reached_fraction", "mean ends reached", 2),
                    ("mean_width_error", "mean width error", 3),
                    ("mean_centreline_mean_mm", "mean centreline (mm)", 3))


def faithful_rows(doc: dict[str, Any]) -> list[str]:
    """The faithful-task table of a ``benchmarks/faithful_report.py collect`` record."""
    head = ["env", "policy", "episodes", *(c[1] for c in FAITHFUL_COLUMNS)]
    rows = []
    for run in doc["runs"]:
        env = run["env_id"].split("/")[-1]
        budget = run["env_kwargs"].get("max_iterations", 10)
        name = run["policy"] + (" (" + ", ".join(f"{k} {v}" for k, v in run["settings"].items())
                                + ")" if run["settings"] else "")
        entries = {k: {"value": run["summary"].get(k), "ci": run["ci"].get(k)}
                   for k, _, _ in FAITHFUL_COLUMNS}
        cells = [ci_cell(entries, key, d) for key, _, d in FAITHFUL_COLUMNS]
        rows.append([f"`{env}` ({budget} exec.)", name, str(len(run["episodes"])), *cells])
    return table(head, rows)


def faithful_table(rec: Records) -> list[str]:
    doc = rec("figures/faithful_test")
    return faithful_rows(doc) + ["", "Record `docs/figures/faithful_test.json`; each row's command "
                                     "is in its run."]


# -- the thesis's case studies ---------------------------------------------------------------

REPLICATE = "figures/replicate_cases_seeds0-7"
#: generated drawings run at case 1's steps (``robodraw replicate synthetic:ID --case 1``)
REPLICATE_GENERATED = ("figures/replicate_synthetic28_case1", "figures/replicate_synthetic18_case1")
CASE_TITLES = {1: "case 1, line drawing", 2: "case 2, 親情", 3: "case 3, 虎"}


def _steps(case: dict[str, Any]) -> str:
    st = case["steps"]
    return f"{num(st['dz_mm'], 1)} mm, {st['dl_px']:g} px"


def _ordinal(k: int) -> str:
    return f"{k}{'st' if k == 1 else 'nd' if k == 2 else 'rd' if k == 3 else 'th'}"


def _range(r: list[float], digits: int) -> str:
    return f"{num(r[0], digits)}–{num(r[1], digits)}" if digits == 0 else \
        f"{num(r[0], digits)}, {num(r[1], digits)}"


def replicate_table(rec: Records) -> list[str]:
    doc = rec(REPLICATE)
    rows = []
    for c in doc["cases"]:
        s = c["summary"]
        n = len(s["accepted_at"])
        acc = sum(a is not None for a in s["accepted_at"])
        rows.append([CASE_TITLES[c["case"]], _steps(c), _ordinal(s["thesis_accepted_at"]),
                     f"**{s['accepted_median']:g}** [{_range(s['accepted_range'], 0)}]",
                     f"{acc} of {n}", f"{num(s['thesis_z_accepted_mm'], 1)} mm",
                     f"**{num(s['z_accepted_median'], 1)}** [{_range(s['z_accepted_range'], 1)}]"])
    return table(["", "steps", "accepted at: thesis", "sim median [range]", "accepted in",
                  "z at acceptance: thesis", "sim median [range]"], rows) + [
        "", f"Record `docs/{REPLICATE}.json`" + (f": `{doc['command']}`" if doc.get("command") else "")
            + f"; medians and ranges over the {n} seeds of each case."]


def replicate_executions_table(rec: Records, executions: int = 7) -> list[str]:
    doc = rec(REPLICATE)
    rows = []
    for c in doc["cases"]:
        s = c["summary"]
        per = {p["execution"]: p for p in s["per_execution"]}
        thesis = []
        for k in range(1, executions + 1):
            v = per[k]["thesis_connected"] if k in per else None
            if k > s["thesis_accepted_at"]:
                thesis.append("")  # the thesis stopped there
            elif v is not None:
                thesis.append(num(v, 2))
            elif k == 1:
                thesis.append("—")
            else:
                thesis.append(f'"{s["thesis_account"][k - 1]}"')
        rows.append([f"thesis case {c['case']}", *thesis])
        n = len(s["accepted_at"])
        rows.append([f"sim case {c['case']} (`{c['drawing']}`), median of {n} seeds",
                     *(num(per[k]["connected_median"], 2) if k in per else "" for k in
                       range(1, executions + 1))])
    for name in REPLICATE_GENERATED:
        try:
            g = rec(name)
        except InputError:
            continue
        s = g["summary"]
        n = len(s["accepted_at"])
        acc = [a for a in s["accepted_at"] if a is not None]
        per = {p["execution"]: p for p in s["per_execution"]}
        rows.append([f"generated `{g['drawing']}`, case 1's steps (accepted {len(acc)} of {n}"
                     + (f", median {s['accepted_median']:g}th" if acc else "") + "), median of "
                     f"{n} seeds",
                     *(num(per[k]["connected_median"], 2) if k in per else "" for k in
                       range(1, executions + 1))])
    return table(["execution", *map(str, range(1, executions + 1))], rows) + [
        "", "Fraction of junctions connected per execution; thesis: its numbers, or its words "
            "where it gives none (§5.3). Records: `docs/" + REPLICATE + ".json`"
            + "".join(f", `docs/{g}.json`" for g in REPLICATE_GENERATED
                      if (rec.root / f"{g}.json").is_file()) + "."]


UNSEEN = "figures/unseen_dense_seeds0-1"


def unseen_table(rec: Records) -> list[str]:
    doc = rec(UNSEEN)
    rows = []
    names = {"small": "small (case 2's scale and steps)", "large": "large (case 1's scale and steps)"}
    for key, s in doc["scales"].items():
        conn = " / ".join(num(v, 2) for v in s["connected_median"][:3])
        rows.append([names.get(key, key), f"{s['accepted']} of {s['episodes']}",
                     "—" if s["accepted_median"] is None else f"{s['accepted_median']:g}",
                     "—" if s["z_accepted_median"] is None else f"{num(s['z_accepted_median'], 1)} mm",
                     conn])
    return table(["unseen dense characters", "accepted within 10 (count of episodes)",
                  "median execution of acceptance", "median z at acceptance",
                  "median connected at executions 1 / 2 / 3"], rows) + [
        "", f"Record `docs/{UNSEEN}.json` (characters {doc['chars']}, seeds {doc['seeds']})."]


TUFT_FIT = "fits/tuft_thesis_cases"
CONSTANTS = (("friction_coeff", "friction μ", ""), ("preload_N", "hair-tip preload N₀", " N"),
             ("normal_stiffness_N_mm", "friction growth with depth k_n", " N/mm"),
             ("drag_Ns_m_per_mm", "viscous paper drag c_v", " N·s/m per mm"))


def tuft_fit_table(rec: Records) -> list[str]:
    doc = rec(TUFT_FIT)
    fit = doc["fits"][doc["adopted"]]
    best = fit["best"]
    rng = {p["name"]: p for p in fit["settings"]["params"]}
    rows = [[label, f"{best['values'][k]:.3g}{unit}", f"{rng[k]['lo']:g}–{rng[k]['hi']:g}{unit}"]
            for k, label, unit in CONSTANTS]
    lines = table(["constant", "fitted", "range searched (log)"], rows)
    res = []
    for label, part in (("previous defaults", fit["defaults_before"]), ("fitted", best)):
        cells = []
        for case in ("1", "2", "3"):
            r = part["cases"][case]["residual"]
            never = all(a is None for a in part["cases"][case]["accepted_at"])
            cells.append(f"{r['total']:.1f} (junctions {r['junctions']:.2f})"
                         + (" never accepted" if never else ""))
        res.append([label, *cells, f"**{part['loss']:.1f}**" if label == "fitted"
                    else f"{part['loss']:.1f}"])
    seeds = fit["settings"]["seeds"]
    lines += ["", *table([f"residual on the fit's seeds {seeds}", "case 1", "case 2", "case 3",
                          "total"], res),
              "", f"Record `docs/{TUFT_FIT}.json`: {fit['settings']['optimiser']}, "
                  f"{fit['evaluations']} evaluations of {len(seeds)} seeds × 3 cases, "
                  f"{fit['seconds'] / 60:.0f} min."]
    return lines


TWIN_RECORDS = ("figures/twin_test_580", "figures/twin_test_580_faithful")
TWIN_LABELS = {"none": "none (the corrector starts on the robot)", "mean": "the library's mean brush",
               "fitted": "**fitted** to the brush's calibration sheet", "true": "the true brush (bound)"}


def _cell(v: Any, ci: Any, digits: int) -> str:
    if v is None:
        return "—"
    band = f" [{num(ci[0], digits)}, {num(ci[1], digits)}]" if ci else ""
    return num(float(v), digits) + band


def twin_table(rec: Records) -> list[str]:
    """The brush twin's sim test (``benchmarks/twin_report.py``): per task and twin, real
    executions and first-execution acceptance on the same seeds; the fit's errors below."""
    rows, notes, fits = [], [], []
    for name in TWIN_RECORDS:
        doc = rec(name)
        task = doc["env_id"].split("/")[-1]
        for cond, c in doc["conditions"].items():
            rows.append([f"`{task}`, {doc['policy']}", TWIN_LABELS.get(cond, cond),
                         str(c["episodes"]),
                         _cell(c["first_accepted_rate"], c["first_accepted_ci"], 2),
                         _cell(c["median_real_executions"], c["median_real_executions_ci"], 1),
                         _cell(c["mean_real_executions"], c["mean_real_executions_ci"], 2),
                         num(c["median_twin_executions"], 0),
                         _cell(c["success_rate"], c["success_ci"], 2),
                         _cell(c["mean_final_f1"], c["mean_final_f1_ci"], 3)])
        prov = doc.get("provenance", {})
        notes.append(f"`docs/{name}.json`: `{prov.get('command', '?')}` at "
                     f"{(prov.get('commit') or '?')[:7]}, {prov.get('date', '?')[:10]}")
        f = doc.get("fit")
        if f:
            fits.append([f"`{task}`", str(f["fits"]),
                         _cell(f["median_width_error_mm"], f["median_width_error_ci"], 3),
                         _cell(f["median_end_offset_error_mm"], f["median_end_offset_error_ci"], 3),
                         f"{num(f['worst_width_error_mm'], 2)} / {num(f['worst_end_offset_error_mm'], 2)}",
                         num(f["within_targets"], 2),
                         f"{num(f['median_fit_seconds'], 0)} / {num(f['worst_fit_seconds'], 0)}"])
    head = ["task, corrector", "rehearsed on", "episodes", "accepted at the 1st real execution "
            "(Wilson 95 % CI)", "median real executions (bootstrap CI)", "mean real executions",
            "median twin executions", "accepted (Wilson CI)", "mean final F1"]
    lines = table(head, rows)
    if fits:
        lines += ["", *table(["fit on", "brushes fitted", "median abs. Δ width vs z, mm (CI)",
                              "median abs. Δ end offset vs z, mm (CI)", "worst Δ width / offset, mm",
                              "within 0.15 / 0.3 mm", "fit s, median / worst"], fits)]
    return lines + ["", *("Record " + n for n in notes)]


ALGOS = "figures/algos_train_192"
ALGO_NAMES = {"ppo": "PPO", "sac": "SAC", "tqc": "TQC (sb3-contrib)"}


def algos_table(rec: Records) -> list[str]:
    """PPO / SAC / TQC on the same budget: training, then the test split, then paired."""
    doc = rec(ALGOS)
    train = doc["training"]
    rows = []
    for s in doc["summaries"]:
        name = s["name"]
        t = train.get(name) or {}
        v = t.get("validation") or {}
        rows.append([ALGO_NAMES.get(name, POLICY_NAMES.get(name, name)),
                     f"{t['timesteps']:,}".replace(",", " ") if t else "—",
                     f"{t['wall_s'] / 60:.0f}" if t else "—",
                     f"{v['best_at']:,}".replace(",", " ") if v else "—",
                     ci_cell(s, "success_rate", 2), ci_cell(s, "median_iterations", 1),
                     ci_cell(s, "mean_iterations", 2), ci_cell(s, "mean_final_f1", 3)])
    groups = ["all"] * len(rows)
    _bold_best(rows, groups, 4, max)
    _bold_best(rows, groups, 6, min)
    _bold_best(rows, groups, 7, max)
    head = ["policy", "env steps", "wall min", "best on val at step", "success (Wilson 95 % CI)",
            "median executions (accepted)", "mean executions", "mean final F1"]
    paired = []
    for p in doc["paired"]:
        for a in p["against"]:
            if a["other"] not in train:  # the learned ones against each other
                continue
            n = next(iter(a["differences"].values()))["episodes"]
            paired.append([f"{ALGO_NAMES.get(p['policy'], p['policy'])} − "
                           f"{ALGO_NAMES.get(a['other'], a['other'])}", str(n),
                           *(_diff(a["differences"].get(k), d) for k, _, d in PAIRED_COLUMNS)])
    seen: set[tuple[str, ...]] = set()
    kept = []
    for r in paired:  # each pair once, as the first policy against the later ones
        key = tuple(sorted(r[0].split(" − ")))
        if key not in seen:
            seen.add(key)
            kept.append(r)
    paired = kept
    cmd = doc["run"].get("command", "")
    return table(head, rows) + ["", *table(["difference", "paired episodes",
                                            *(f"{h} (95 % CI)" for _, h, _ in PAIRED_COLUMNS)],
                                           paired),
                                "", f"Record `docs/{ALGOS}.json` ({doc['what']}): `{cmd}`; "
                                    "each algorithm's training command is in its `training` entry."]


TABLES: dict[str, Callable[[Records], list[str]]] = {
    "bench": bench_table,
    "rectify": rectify_table,
    "order_vpype": vpype_table,
    "correctors_192": correctors_192_table,
    "learned_580": learned_580_table,
    "learned_paired": learned_paired_table,
    "faithful": faithful_table,
    "replicate": replicate_table,
    "replicate_executions": replicate_executions_table,
    "unseen": unseen_table,
    "tuft_fit": tuft_fit_table,
    "twin": twin_table,
    "algos": algos_table,
}


def render(text: str, rec: Records) -> tuple[str, list[str]]:
    """``text`` with every marked table rendered from the records, and the names rendered."""
    done: list[str] = []

    def sub(m: re.Match) -> str:
        name = m.group("name")
        if name not in TABLES:
            raise InputError(f"README: unknown figures table {name!r} (known: {', '.join(TABLES)})")
        done.append(name)
        return m.group(1) + "\n".join(TABLES[name](rec)) + "\n" + m.group(4)

    return MARK.sub(sub, text), done


def check(readme: Path, root: Path) -> list[str]:
    """The tables whose text in ``readme`` differs from what the records render."""
    text = readme.read_text(encoding="utf-8")
    rec = Records(root)
    have = {m.group("name"): m.group("body") for m in MARK.finditer(text)}
    return [name for name, body in have.items()
            if name in TABLES and body != "\n".join(TABLES[name](rec)) + "\n"]
