"""Figures come from records: every figure says its statistic and n, timings carry a ratio to
a reference measured in the same run, and the README's tables are what the records render."""

from __future__ import annotations

import importlib
import json
import re
import shutil
from pathlib import Path

import pytest

from agents.reports.figures import MARK, TABLES, Records, check, render
from robodraw.bench_suites import SUITES, select
from robodraw.cli import main
from robodraw_core.records import Described, FigureSpec, describe, per_reference, reference_ms

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def test_the_readme_says_what_its_records_render() -> None:
    assert check(README, ROOT / "docs") == []
    assert main(["figures", "--check"]) == 0


def test_every_readme_table_is_rendered_by_a_known_renderer() -> None:
    names = [m.group("name") for m in MARK.finditer(README.read_text(encoding="utf-8"))]
    assert sorted(names) == sorted(TABLES)  # none missing from the README, none unknown
    assert len(set(names)) == len(names)


def _copy(tmp_path: Path) -> tuple[Path, Path]:
    readme = tmp_path / "README.md"
    shutil.copy(README, readme)
    docs = tmp_path / "docs"
    shutil.copytree(ROOT / "docs" / "figures", docs / "figures")
    shutil.copytree(ROOT / "docs" / "fits", docs / "fits")
    return readme, docs


def test_a_hand_edited_figure_fails_the_check(tmp_path, capsys) -> None:
    readme, docs = _copy(tmp_path)
    text = readme.read_text(encoding="utf-8")
    # the tuned rule's success at 580 px, typed over by hand
    body = next(m for m in MARK.finditer(text) if m.group("name") == "learned_580").group("body")
    edited = body.replace("| rule, tuned | 60 | 0.93", "| rule, tuned | 60 | 0.97", 1)
    assert edited != body
    readme.write_text(text.replace(body, edited), encoding="utf-8")
    assert check(readme, docs) == ["learned_580"]
    assert main(["figures", "--check", "--readme", str(readme), "--records", str(docs)]) == 1
    assert "learned_580" in capsys.readouterr().err
    # rendering puts the record's figure back, and the check passes again
    assert main(["figures", "--readme", str(readme), "--records", str(docs)]) == 0
    assert readme.read_text(encoding="utf-8") == text
    assert check(readme, docs) == []


def test_a_new_record_changes_the_readme_only_through_the_command(tmp_path) -> None:
    readme, docs = _copy(tmp_path)
    rec = docs / "figures" / "bench_sim.json"
    doc = json.loads(rec.read_text())
    doc["figures"]["sim_execute_ms"]["value"] = 123.45
    doc["figures"]["sim_execute_ms"]["per_reference"] = 0.777
    doc["figures"]["sim_execute_ms"]["noise_per_reference"] = 0.1
    rec.write_text(json.dumps(doc))
    assert check(readme, docs) == ["bench"]
    new, done = render(readme.read_text(encoding="utf-8"), Records(docs))
    assert "bench" in done and "0.777 × ref ±5% (123.5 ms)" in new


def test_a_missing_or_broken_record_is_named(tmp_path) -> None:
    from robodraw_core.errors import InputError

    readme, docs = _copy(tmp_path)
    (docs / "figures" / "bench_vision.json").write_text("{not json")
    with pytest.raises(InputError, match="bench_vision.json: not a readable JSON record"):
        render(readme.read_text(encoding="utf-8"), Records(docs))
    (docs / "figures" / "bench_vision.json").unlink()
    with pytest.raises(InputError, match="bench_vision.json: the record a README table quotes is missing"):
        render(readme.read_text(encoding="utf-8"), Records(docs))


def test_every_bench_row_names_its_statistic_and_n() -> None:
    lines = TABLES["bench"](Records(ROOT / "docs"))
    rows = [ln for ln in lines if ln.startswith("| ") and not ln.startswith("| what")]
    assert len(rows) >= 20
    for row in rows:
        stat = row.split(" | ")[1]
        assert re.match(r"(median|mean|worst|best|fraction|count|value|ratio|rate|paired mean)", stat), row
        assert "n = " in stat, row
    timed = [r for r in rows if " ms)" in r or " s)" in r or "steps/s)" in r]
    # the ratio first (with its spread where the suite ran several times), the time after
    assert timed and all(re.search(r"× ref( ±\d+%)? \(", r) for r in timed), timed


# -- records -------------------------------------------------------------------------------

def test_a_figure_nobody_described_fails_the_record() -> None:
    d = Described((("a_*", FigureSpec("median", "views", "n_views", "ms")),), info=("n_views",))
    out = describe({"a_ms": 10.0, "n_views": 4}, d, reference=50.0, where="suite x")
    assert out["a_ms"]["n"] == 4 and out["a_ms"]["statistic"] == "median"
    assert out["a_ms"]["per_reference"] == 0.2
    with pytest.raises(ValueError, match="suite x: figures without a description .*: b_px"):
        describe({"a_ms": 1.0, "b_px": 2.0}, d, reference=50.0, where="suite x")
    with pytest.raises(ValueError, match="statistic 'average'"):
        FigureSpec("average")


def test_rates_and_times_scale_with_the_reference_in_opposite_directions() -> None:
    # a machine twice as slow: the time doubles, the reference doubles, the ratio holds
    assert per_reference(20.0, "ms", 100.0) == per_reference(40.0, "ms", 200.0) == 0.2
    assert per_reference(10.0, "steps/s", 100.0) == per_reference(5.0, "steps/s", 200.0) == 1.0
    assert per_reference(2.0, "s", 1000.0) == 2.0
    r = reference_ms(repeats=3)
    assert r["reference_ms"] > 0 and r["python_ms"] > 0 and r["numpy_ms"] > 0


def test_every_suite_describes_its_figures_and_says_whether_it_times() -> None:
    for s in SUITES:
        mod = importlib.import_module(s.module)
        assert isinstance(mod.FIGURES, Described), s.name
        assert callable(getattr(mod, s.entry.split(":")[1]))
    assert [s.name for s in select("planners")] == ["planners.quality", "planners.timing"]
    assert not select("planners.quality")[0].timing and select("sim")[0].timing


def test_bench_writes_a_record_of_described_figures(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # its durations: not the user's
    assert main(["bench", "--only", "sim", "--quick", "--no-progress", "--json", "--runs", "2",
                 "--record", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    rec = json.loads((tmp_path / "bench_sim.json").read_text())
    assert rec["suite"] == "sim" and rec["quick"] is True and rec["commit"]
    assert rec["command"].startswith("robodraw bench") or "pytest" in rec["command"]
    assert rec["machine"]["cores"] >= 1 and rec["reference"]["reference_ms"] > 0
    figs = rec["figures"]
    assert figs == doc["suites"]["sim"]["figures"]
    t = figs["sim_execute_ms"]
    assert t["statistic"] == "median" and t["n"] == 3 and t["unit"] == "ms"
    assert t["per_reference"] == pytest.approx(t["value"] / rec["reference"]["reference_ms"], rel=1e-3)
    # two runs: a timing that varied is their median, its noise their spread
    varied = [f for f in figs.values() if "runs" in f]
    assert varied and all(f["unit"] in ("ms", "x") for f in varied)
    v = varied[0]
    assert len(v["runs"]) == 2 and v["value"] == pytest.approx(sum(v["runs"]) / 2, abs=1e-3)
    assert v["noise"] == pytest.approx(abs(v["runs"][0] - v["runs"][1]) / v["value"], abs=2e-3)
    timed = next(f for f in varied if f["unit"] == "ms")
    assert len(timed["runs_per_reference"]) == 2 and timed["noise_per_reference"] >= 0
    ref = rec["reference"]
    assert len(ref["timed_ms"]) == 3  # before the first run, after each of the two
    assert rec["runs"] == 2
    assert figs["sim_pavilion_tuft_over_fast"]["statistic"] == "ratio"
    assert "per_reference" not in figs["sim_pavilion_tuft_over_fast"]  # a ratio needs none
    # the suite's wall time is remembered for --list on this machine
    assert main(["bench", "--list", "--quick"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("sim "))
    assert "last run here" in line


def test_bench_lists_its_suites_and_refuses_an_unknown_one(capsys, monkeypatch, tmp_path) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert main(["bench", "--list"]) == 0
    out = capsys.readouterr().out
    for s in SUITES:
        assert s.name in out
    assert "may run in parallel" in out and "timings" in out
    assert main(["bench", "--only", "nosuch"]) == 2
    assert "--only 'nosuch': no such suite" in capsys.readouterr().err
