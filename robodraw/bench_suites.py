"""The benchmark suites behind ``robodraw bench``: which there are, whether they measure
timings, running them (quality-only suites in parallel, timing suites alone), and the record
each writes (``robodraw_core.records``).

A suite is a ``run(quick) -> dict`` function beside a ``FIGURES`` description of every figure
it returns; a figure nobody described fails the run, so no record carries a number whose
statistic or n a reader would have to reconstruct from code.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robodraw_core import records
from robodraw_core.errors import InputError


@dataclass(frozen=True)
class Suite:
    name: str
    entry: str  # "module:function"
    timing: bool  # measures times: runs alone, never beside another suite
    what: str

    @property
    def module(self) -> str:
        return self.entry.split(":")[0]


SUITES: tuple[Suite, ...] = (
    Suite("planners.quality", "planners.bench:run_quality", False,
          "extraction (strokes whole, junctions) on the report split; stroke order vs LKH"),
    Suite("planners.timing", "planners.bench:run_timing", True,
          "extraction time per 580 px drawing (median, worst); the order solver's time"),
    Suite("vision", "robodraw_env.vision.bench:run_benchmarks", True,
          "rectification by case (errors, refusals, times), the GA, one assessment"),
    Suite("sim", "robodraw_env.sim.bench:run_benchmarks", True,
          "one sim execution: the surrogate, the pymunk tuft, their ratio"),
    Suite("env", "robodraw_env.bench:run_benchmarks", True,
          "env steps/s (DrawTrain-v0, DrawFull-v0), assessment with and without stroke measures"),
    Suite("stroke", "planners.stroke_bench:run_benchmarks", True,
          "the chapter-6 stroke planner on report Kai strokes: IoU vs the disc baseline, time"),
    Suite("hardware", "hardware.bench:run_benchmarks", True,
          "G-code streaming over a pty, a 3-execution tiger episode on emulated grblHAL"),
)


def select(only: str) -> list[Suite]:
    """The suites ``--only`` names (a suite name or its prefix, or a suite's module), all if
    empty."""
    keys = [s.strip() for s in only.split(",") if s.strip()]
    if not keys:
        return list(SUITES)
    chosen = [s for s in SUITES if any(s.name.startswith(k) or s.module == k for k in keys)]
    if not chosen:
        raise InputError(f"--only {only!r}: no such suite; expected names or prefixes of "
                         + ", ".join(s.name for s in SUITES))
    return chosen


def _run_one(entry: str, quick: bool) -> tuple[dict[str, Any], float]:
    mod_name, fn = entry.split(":")
    mod = importlib.import_module(mod_name)
    t0 = time.perf_counter()
    figures = getattr(mod, fn)(quick=quick)
    return figures, time.perf_counter() - t0


def _described(suite: Suite, figures: dict[str, Any], reference: float, quick: bool
               ) -> dict[str, Any]:
    mod = importlib.import_module(suite.module)
    return records.describe(figures, mod.FIGURES, reference, f"suite {suite.name}", quick)


def _combine(runs: list[dict[str, Any]]) -> tuple[dict[str, Any], dict[str, list[Any]]]:
    """Several runs of one suite → each figure's median over the runs (its value when every
    run agrees) and, for the figures that differed, every run's value."""
    import numpy as np

    out: dict[str, Any] = {}
    varied: dict[str, list[Any]] = {}
    for key, first in runs[0].items():
        vals = [r.get(key) for r in runs]
        if all(v == first for v in vals):
            out[key] = first
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[key] = round(float(np.median(vals)), 4)
            varied[key] = vals
        else:
            out[key] = first
            varied[key] = vals
    return out, varied


def run_suites(suites: list[Suite], quick: bool = False, jobs: int = 1,
               progress: bool = True, runs: int = 1) -> dict[str, Any]:
    """Run ``suites``; the record: provenance, the reference before and after, and per suite
    its wall time and described figures. Quality suites go first (``jobs`` at a time), then
    the timing suites one by one with the reference timed around them, each ``runs`` times:
    a figure is then the median over the runs, and its ``noise`` the runs' spread."""
    from tqdm import tqdm

    quality = [s for s in suites if not s.timing]
    timing = [s for s in suites if s.timing]
    raw: dict[str, tuple[dict[str, Any], float]] = {}
    known = durations()
    bar = tqdm(total=len(suites), desc="bench", unit="suite", file=sys.stderr, disable=not progress)

    def _note(s: Suite) -> None:
        d = known.get(s.name, {}).get("quick" if quick else "full")
        typ = f" (typically {d['wall_s']:.0f} s)" if d else ""
        bar.set_postfix_str(s.name + typ)
        if not progress:
            print(f"[bench] {s.name}{typ} ...", file=sys.stderr, flush=True)

    prov = records.provenance()
    if jobs > 1 and len(quality) > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futs = {s.name: pool.submit(_run_one, s.entry, quick) for s in quality}
            for s in quality:
                _note(s)
                raw[s.name] = futs[s.name].result()
                bar.update(1)
    else:
        for s in quality:
            _note(s)
            raw[s.name] = _run_one(s.entry, quick)
            bar.update(1)
    # the reference is timed around every timing suite: a shared machine's speed drifts over
    # a long run, and a timing is divided by the reference of its own minutes
    spread: dict[str, dict[str, list[Any]]] = {}
    refs: dict[str, dict[str, Any]] = {}
    first = records.reference_ms()
    before = first
    run_refs: dict[str, list[float]] = {}
    for s in timing:
        _note(s)
        done, around = [], [before["reference_ms"]]
        for _ in range(runs):  # the reference is timed between runs too: each run has its own
            done.append(_run_one(s.entry, quick))
            after = records.reference_ms()
            around.append(after["reference_ms"])
        figures, spread[s.name] = _combine([d[0] for d in done])
        raw[s.name] = (figures, float(sum(d[1] for d in done) / runs))
        run_refs[s.name] = [(a + b) / 2.0 for a, b in zip(around[:-1], around[1:])]
        refs[s.name] = {"reference_ms": round(sum(around) / len(around), 2),
                        "timed_ms": around,
                        "drift": round(around[-1] / around[0] - 1.0, 3)}
        before = after
        bar.update(1)
    bar.close()
    out: dict[str, Any] = {
        "schema": "robodraw.bench/2", **prov, "quick": quick, "runs": runs,
        "reference": first, "suites": {}}
    for s in suites:
        figures, wall = raw[s.name]
        ref = refs.get(s.name, {"reference_ms": first["reference_ms"]})["reference_ms"]
        described = _described(s, figures, ref, quick)
        for key, vals in spread.get(s.name, {}).items():
            fig = described[key]
            fig["runs"] = vals
            if all(isinstance(v, (int, float)) for v in vals) and fig["value"]:
                fig["noise"] = round((max(vals) - min(vals)) / abs(float(fig["value"])), 3)
                if "per_reference" in fig:  # each run against its own reference: what carries
                    per = [records.per_reference(float(v), fig["unit"], r)
                           for v, r in zip(vals, run_refs[s.name])]
                    fig["runs_per_reference"] = per
                    fig["noise_per_reference"] = round((max(per) - min(per)) / fig["per_reference"], 3)
        out["suites"][s.name] = {"wall_s": round(wall, 1), "timing": s.timing, "what": s.what,
                                 **({"reference": refs[s.name]} if s.name in refs else {}),
                                 "figures": described}
    remember(out)
    return out


def describe_suite(record: dict[str, Any], name: str) -> dict[str, Any]:
    """One suite's record (what ``--record`` writes): the run's provenance, that suite's
    reference (timed before and after it) and figures, and how to read their noise."""
    head = {k: v for k, v in record.items() if k not in ("suites", "reference")}
    return {**head, "suite": name, **record["suites"][name],
            "noise": ("figures that are not timings are deterministic for this command (seeded "
                      "data): a rerun gives the same value, and with --runs K every run did; a "
                      "timing's noise is the spread (max - min over the median) of its K runs "
                      "where K > 1 (noise: absolute; noise_per_reference: each run over the "
                      "reference timed around it), else at least the reference's drift over "
                      "the suite (reference.drift); compare per_reference across machines, not "
                      "the absolute time")}


# -- typical durations on this machine ---------------------------------------------------------

def _cache_file() -> Path:
    import os

    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "robodraw" / "bench_durations.json"


def _machine_key() -> str:
    m = records.machine()
    return f"{m['cpu']} x{m['cores']}"


def remember(record: dict[str, Any]) -> None:
    """Keep each suite's wall time for ``--list`` and the progress line (per machine)."""
    import contextlib

    f = _cache_file()
    with contextlib.suppress(OSError, ValueError):
        data = json.loads(f.read_text()) if f.is_file() else {}
        mine = data.setdefault(_machine_key(), {})
        mode = "quick" if record.get("quick") else "full"
        for name, suite in record["suites"].items():
            mine.setdefault(name, {})[mode] = {"wall_s": suite["wall_s"], "where": "last run here"}
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(data, indent=1))


def durations(figures_dir: Path | None = None) -> dict[str, dict[str, dict[str, Any]]]:
    """Suite → mode → {wall_s, where}: the last run on this machine, else the committed
    record's (with the machine it was measured on)."""
    import contextlib

    out: dict[str, dict[str, dict[str, Any]]] = {}
    root = figures_dir or Path(__file__).resolve().parents[1] / "docs" / "figures"
    for f in sorted(root.glob("bench_*.json")) if root.is_dir() else ():
        with contextlib.suppress(OSError, ValueError, KeyError):
            r = json.loads(f.read_text())
            mode = "quick" if r.get("quick") else "full"
            out.setdefault(r["suite"], {})[mode] = {
                "wall_s": float(r["wall_s"]),
                "where": f"committed record, {r['machine']['cpu']} x{r['machine']['cores']}"}
    f = _cache_file()
    with contextlib.suppress(OSError, ValueError):
        mine = json.loads(f.read_text()).get(_machine_key(), {}) if f.is_file() else {}
        for name, modes in mine.items():
            out.setdefault(name, {}).update(modes)
    return out
