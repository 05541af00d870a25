"""The run report: valid HTML, every image present, one section per execution with its figures."""

from __future__ import annotations

import base64
import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.report_run import load_run, write_run_report
from agents.rule import RulePolicy
from agents.run import run_logged
from robodraw.cli import main


class Page(HTMLParser):
    """Collects what the tests look at, and checks that every tag is closed in order."""

    VOID = {"img", "input", "br", "meta", "hr", "link", "source", "wbr"}
    SVG_VOID_OK = {"circle", "line", "rect", "polyline", "polygon", "path", "image"}

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.sections: list[dict] = []
        self.srcs: list[str] = []
        self.hrefs: list[str] = []
        self.scripts_src: list[str] = []
        self._metric: tuple[dict, str] | None = None
        self._row: dict | None = None
        self._text: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section" and "execution" in (a.get("class") or ""):
            self.sections.append({"id": a.get("id"), "index": a.get("data-index"), "metrics": {},
                                  "nodes": [], "dl": {}, "hidden": "hidden" in a})
        if tag in ("img", "image"):
            self.srcs.append(a.get("src") or a.get("xlink:href") or "")
        if "href" in a:
            self.hrefs.append(a["href"])
        if tag == "script" and a.get("src"):
            self.scripts_src.append(a["src"])
        sec = self.sections[-1] if self.sections and "section" in self.stack + [tag] else None
        if tag == "td" and sec is not None and ("data-metric" in a or "data-dl" in a):
            self._metric = (sec, a.get("data-metric") or f"dl:{a['data-dl']}")
            self._text = []
        if tag == "b" and sec is not None and a.get("data-metric"):
            self._metric = (sec, a["data-metric"])
            self._text = []
        if tag == "tr" and sec is not None and "data-node" in a:
            self._row = {"node": int(a["data-node"]), "open": "open" in (a.get("class") or ""), "cells": []}
        if tag == "td" and self._row is not None:
            self._text = []
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in self.VOID:
            self.stack.pop()

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
            if tag in self.stack:
                while self.stack and self.stack.pop() != tag:
                    pass
            return
        self.stack.pop()
        if tag in ("td", "b") and self._metric is not None:
            sec, key = self._metric
            if key.startswith("dl:"):
                sec["dl"][int(key[3:])] = "".join(self._text).strip()
            else:
                sec["metrics"][key] = "".join(self._text).strip()
            self._metric = None
        elif tag == "td" and self._row is not None:
            self._row["cells"].append("".join(self._text).strip())
        elif tag == "tr" and self._row is not None:
            self.sections[-1]["nodes"].append(self._row)
            self._row = None

    def handle_data(self, data):
        self._text.append(data)


def parse(path: Path) -> Page:
    p = Page()
    p.feed(path.read_text(encoding="utf-8"))
    p.close()
    assert not p.errors, p.errors[:5]
    assert not p.stack, f"unclosed tags: {p.stack}"
    return p


def _env(**kw):
    return gym.make("robodraw/Draw-v0", max_iterations=3, min_iou=1.0, **kw)  # never accepted: 3 executions


@pytest.fixture(scope="module")
def run3(tmp_path_factory, small_drawing) -> Path:
    d = tmp_path_factory.mktemp("report") / "run"
    run_logged(_env(), RulePolicy(), small_drawing, d, seed=2,
               meta={"policy": "rule", "env_id": "robodraw/Draw-v0", "backend": "sim",
                     "command": ["robodraw", "run", "x.png", "--seed", "2"]})
    return d


def _entries(run: Path) -> list[dict]:
    return [json.loads(x) for x in (run / "log.jsonl").read_text().splitlines()]


def test_three_executions_three_sections_with_their_metrics(run3, tmp_path):
    out = write_run_report(run3, tmp_path / "r.html")
    page = parse(out)
    entries = _entries(run3)
    assert len(entries) == 3
    assert [s["id"] for s in page.sections] == ["exec-1", "exec-2", "exec-3"]
    assert not any(s["hidden"] for s in page.sections)  # without JS every execution is readable
    cfg = json.loads((run3 / "run.json").read_text())["env_config"]
    for sec, e in zip(page.sections, entries):
        m = sec["metrics"]
        assert m["iou"] == f"{e['iou']:.4f}" and m["f1"] == f"{e['f1']:.4f}"
        assert m["z_mm"] == f"{e['z_mm']:.2f}"
        assert m["thickness_ratio"] == f"{e['thickness_ratio']:.4f}"
        assert m["junctions"] == f"{e['junctions_connected']} / {e['junctions_total']}"
        assert m["ends"] == f"{e['ends_covered']} / {e['ends_total']}"
        if e.get("action") is None:
            assert "dz_mm" not in m  # the preliminary scheme had no correction
        else:
            assert m["dz_mm"] == f"{np.clip(e['action'][0], -1, 1) * cfg['dz_max_mm']:+.2f}"
            slots = json.loads((run3 / f"iter_{e['index']:02d}" / "nodes.json").read_text())["slots"]
            moved = {k: e["action"][1 + k] * cfg["dl_max_px"] for k in range(len(slots)) if e["action"][1 + k]}
            assert {k: float(v) for k, v in sec["dl"].items()} == pytest.approx(moved, abs=0.006)
    assert entries[1].get("action") is not None


def test_node_table_matches_the_env(run3):
    """The report recomputes node status from the files; it must equal what the env reported."""
    page = parse(write_run_report(run3, run3 / "r2.html"))
    for sec in page.sections:
        d = run3 / f"iter_{int(sec['index']):02d}"
        status = json.loads((d / "nodes.json").read_text())["status"]
        plan = json.loads((d / "plan.json").read_text())
        assert {r["node"] for r in sec["nodes"]} == {j["id"] for j in plan["junctions"]}
        for r in sec["nodes"]:
            ok = status[str(r["node"])][0]
            assert r["open"] == (not ok)
            elong = max([v for sid, w, v in plan["elongation_px"]
                         if any([sid, w] == list(end) for j in plan["junctions"] if j["id"] == r["node"]
                                for end in j["ends"])] or [0.0])
            assert float(r["cells"][5]) == pytest.approx(elong, abs=0.051)  # elongation so far


def test_every_referenced_image_exists(run3, tmp_path):
    linked = parse(write_run_report(run3, run3 / "linked.html", embed=False))
    assert len(linked.srcs) >= 1 + 3 * 3  # target + captured/rectified/overlap per execution
    for s in linked.srcs:
        assert not s.startswith(("http:", "https:", "//")), s
        assert (run3 / s).is_file(), s
    # the default page embeds them: each is a decodable image, and the page needs no network
    embedded = parse(write_run_report(run3, tmp_path / "alone" / "r.html"))
    assert len(embedded.srcs) == len(linked.srcs)
    for s in embedded.srcs:
        assert s.startswith(("data:image/png;base64,", "data:image/jpeg;base64,")), s[:40]
        img = cv2.imdecode(np.frombuffer(base64.b64decode(s.split(",", 1)[1]), np.uint8), cv2.IMREAD_COLOR)
        assert img is not None and img.size > 0
    assert not embedded.scripts_src
    assert all(not h.startswith(("http:", "https:")) for h in embedded.hrefs)


def test_old_run_dir_without_new_files_renders_the_same_nodes(run3, tmp_path):
    old = tmp_path / "old"
    shutil.copytree(run3, old)
    for f in old.glob("iter_*/nodes.json"):
        f.unlink()
    meta = json.loads((old / "run.json").read_text())
    del meta["command"]
    (old / "run.json").write_text(json.dumps(meta))
    new_run, old_run = load_run(run3), load_run(old)
    for a, b in zip(new_run.executions, old_run.executions):
        assert [(n.id, n.slot, n.ok, n.dl_px) for n in a.nodes] == [(n.id, n.slot, n.ok, n.dl_px) for n in b.nodes]
    html = write_run_report(old).read_text()
    assert "reconstructed from run.json" in html and "--seed 2" in html
    assert "as recorded by the run" in write_run_report(run3, tmp_path / "n.html").read_text()


class Crash(Exception):
    pass


def test_a_run_in_progress_shows_what_is_there(tmp_path, small_drawing):
    def crash_at_two(info):
        if info["executions"] == 2:
            raise Crash

    d = tmp_path / "live"
    with pytest.raises(Crash):
        run_logged(_env(), RulePolicy(), small_drawing, d, seed=1, progress=crash_at_two)
    (d / ".iter_03.tmp").mkdir()  # the execution being written
    (d / "iter_02" / "captured.png").unlink()  # e.g. a camera that delivered nothing
    page = parse(write_run_report(d))
    assert [s["index"] for s in page.sections] == ["1", "2"]
    html = (d / "report.html").read_text()
    assert "in progress or interrupted" in html and "one being written" in html
    assert "no captured image" in html


def test_cli_report_and_run_prints_it(tmp_path, capsys, small_drawing, run3):
    assert main(["report", str(run3), "--out", str(tmp_path / "x.html"), "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res == {"report": str(tmp_path / "x.html"), "kind": "run", "executions": 3}
    assert main(["report", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip()
    assert "nothing" in err and len(err.splitlines()) == 1
    img = tmp_path / "d.png"
    cv2.imwrite(str(img), np.where(small_drawing.ink, 0, 255).astype(np.uint8))
    out = tmp_path / "run"
    assert main(["run", str(img), "--env-id", "robodraw/DrawTrain-v0", "--max-iterations", "2",
                 "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert f"report: {out / 'report.html'}" in lines
    meta = json.loads((out / "run.json").read_text())
    assert meta["command"][:3] == ["robodraw", "run", str(img)] and "--max-iterations" in meta["command"]
    page = parse(out / "report.html")
    assert 1 <= len(page.sections) <= 2
