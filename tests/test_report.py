"""The run report: valid HTML, every image present, one section per execution with its figures."""

from __future__ import annotations

import base64
import json
import shutil
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.reports.run_page import load_run, write_run_report
from agents.rule import RulePolicy
from agents.run_log.loop import run_logged
from robodraw.cli import main
from tests.report_helpers import parse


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


def test_a_hardware_run_over_the_emulator(tmp_path):
    """A real hardware episode (grbl emulator on a pty, a folder camera, vision rectification)."""
    from hardware.capture import FolderCamera
    from hardware.emulator import ProtocolEmulator
    from hardware.hardware_executor import HardwareExecutor
    from hardware.sheet import render_sheet
    from robodraw_env.corpus import SyntheticSpec, synthetic_drawing
    from tests.hardware_helpers import profile_for

    frames = tmp_path / "frames"
    frames.mkdir()
    with ProtocolEmulator() as emu:
        ex = HardwareExecutor(profile_for(emu.port), camera=FolderCamera(frames, loop=True))
        env = gym.make("robodraw/Draw-v0", executor=ex, rectification="vision", canvas_px=128,
                       max_iterations=3, min_iou=1.0)
        d = synthetic_drawing(np.random.default_rng(1), SyntheticSpec(size=128, min_strokes=3, max_strokes=4))
        u = env.unwrapped
        cv2.imwrite(str(frames / "f01.png"), render_sheet(u.executor.layout_for(u.plan_for(d)), ink=d.ink))
        run_logged(env, RulePolicy(), d, tmp_path / "run", seed=1, meta={"backend": "hardware", "policy": "rule"})
        env.close()
    page = parse(write_run_report(tmp_path / "run", embed=False))
    entries = _entries(tmp_path / "run")
    assert [s["metrics"]["iou"] for s in page.sections] == [f"{e['iou']:.4f}" for e in entries]
    assert page.sections[0]["metrics"]["rectification"].startswith("markers")  # the camera frame was registered
    cam = cv2.imread(str(tmp_path / "run" / "iter_01" / "captured.png"))
    assert cam.shape[:2] != (128, 128)  # the page shows the camera's picture, not the rectified one
    assert "iter_01/captured.png" in page.srcs


def test_watch_rewrites_a_live_page_until_the_run_ends(run3, tmp_path):
    import threading

    from agents.reports.run_page import watch_run_report

    live = tmp_path / "live"
    shutil.copytree(run3, live)
    (live / "summary.json").unlink()  # as during the run
    lines = (live / "log.jsonl").read_text().splitlines(keepends=True)
    (live / "log.jsonl").write_text("".join(lines[:2]))
    writes: list[tuple[int, bool]] = []

    def on_write(path, run):
        html = path.read_text()
        writes.append((len(run.executions), 'http-equiv="refresh"' in html))
        if len(writes) == 1:  # the run goes on: its third execution, then its summary
            (live / "log.jsonl").write_text("".join(lines))
        elif len(writes) == 2:
            shutil.copy(run3 / "summary.json", live / "summary.json")

    t = threading.Thread(target=watch_run_report, args=(live,), kwargs={"every_s": 0.05, "on_write": on_write})
    t.start()
    t.join(timeout=30)
    assert not t.is_alive()
    # the page reloads itself while the run goes on, and stops once it has ended
    assert writes == [(2, True), (3, True), (3, False)]
    assert len(parse(live / "report.html").sections) == 3
