"""``robodraw plan`` and the interim ``robodraw demo`` from the command line."""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from planners.ground_truth import shape
from planners.types import DrawingPlan
from robodraw.cli import main


@pytest.fixture()
def images(tmp_path: Path) -> list[Path]:
    out = []
    for name in ("cross", "tee"):
        p = tmp_path / f"{name}.png"
        Image.fromarray(shape(name).gray).save(p)
        out.append(p)
    return out


def test_json_lines_one_per_image_with_the_documented_keys(images, capsys) -> None:
    assert main(["plan", *map(str, images), "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 2
    for line, path in zip(lines, images):
        rec = json.loads(line)
        assert set(rec) == {"image", "strokes", "junctions", "pen_up_px", "seconds"}
        assert rec["image"] == str(path)
        assert len(rec["strokes"]) == 2 and len(rec["junctions"]) == 1
        for s in rec["strokes"]:
            pts = np.array(s["points"])
            assert pts.ndim == 2 and pts.shape[1] == 2
            assert (pts >= 0).all() and (pts < 160).all()  # input-image pixels
        assert set(rec["junctions"][0]) == {"xy", "radius"}
        # pen-up is the plain distance between consecutive strokes, in order
        st = [np.array(s["points"]) for s in rec["strokes"]]
        d = sum(np.linalg.norm(b[0] - a[-1]) for a, b in zip(st[:-1], st[1:]))
        assert rec["pen_up_px"] == pytest.approx(d, abs=0.05)
        assert 0 < rec["seconds"] < 30


def test_outputs_are_written_and_named_per_input(images, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    out.mkdir()
    rc = main(["plan", *map(str, images), "--out", str(out / "plan.json"),
               "--svg", str(out / "{stem}.svg"), "--gcode", str(out / "prog.nc"),
               "--order", "preorder", "--no-reverse"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "cross.png: 2 strokes, 1 junctions" in text
    for stem in ("cross", "tee"):
        plan = DrawingPlan.load(out / f"plan-{stem}.json")
        assert plan.meta["order"]["method"] == "preorder"
        assert plan.meta["order"]["allow_reverse"] is False
        ET.parse(out / f"{stem}.svg")
        assert "G1 Z" in (out / f"prog-{stem}.nc").read_text()


@pytest.mark.parametrize("content, message", [
    (None, "no such file"),
    (b"GIF89a-not-really", "not an image"),
    (b"hello", "not an image"),
])
def test_bad_inputs_give_one_line_errors_and_exit_2(tmp_path: Path, capsys, content, message) -> None:
    p = tmp_path / "bad.png"
    if content is not None:
        p.write_bytes(content)
    assert main(["plan", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("robodraw plan: error: ") and str(p) in err and message in err
    assert "Traceback" not in err


def test_blank_and_inverted_images(tmp_path: Path, capsys) -> None:
    blank = tmp_path / "blank.png"
    Image.fromarray(np.full((64, 64), 255, np.uint8)).save(blank)
    inv = tmp_path / "inv.png"
    Image.fromarray(255 - shape("cross").gray).save(inv)
    assert main(["plan", str(blank), str(inv), "--json"]) == 2  # one failed, one planned
    cap = capsys.readouterr()
    assert len(cap.out.strip().splitlines()) == 1
    assert json.loads(cap.out)["image"] == str(inv)
    assert "blank" in cap.err and "note:" in cap.err and "inverted" in cap.err


def test_inkml_input_is_dispatched_to_the_tablet_reader(tmp_path: Path, capsys, monkeypatch) -> None:
    p = tmp_path / "pen.inkml"
    p.write_text("<ink/>")
    monkeypatch.setitem(sys.modules, "planners.inkml", None)  # simulate the module missing
    assert main(["plan", str(p)]) == 2
    err = capsys.readouterr().err
    assert "InkML" in err and "not available" in err and str(p) in err


def test_bad_options_are_config_errors(images, capsys) -> None:
    assert main(["plan", str(images[0]), "--theta", "400"]) == 2
    assert "--theta" in capsys.readouterr().err


def test_theta_option_changes_the_reconnection(tmp_path: Path, capsys) -> None:
    p = tmp_path / "star.png"
    Image.fromarray(shape("star").gray).save(p)
    main(["plan", str(p), "--json", "--theta", "0"])
    assert len(json.loads(capsys.readouterr().out)["strokes"]) == 6  # no arm is reconnected
    main(["plan", str(p), "--json"])
    assert len(json.loads(capsys.readouterr().out)["strokes"]) == 3


# 越 has 12 strokes and the angle rule joins two of them; 去 has 5 and the corner rules cut
# one of them in two
@pytest.mark.parametrize(("char", "option", "default", "learned"),
                         [("越", "--pairing", 11, 12), ("去", "--corners", 6, 5)])
def test_the_learned_pairing_and_corners_are_options(tmp_path: Path, capsys, char: str,
                                                     option: str, default: int,
                                                     learned: int) -> None:
    from planners.ground_truth import kanji_drawing

    p = tmp_path / "char.png"
    Image.fromarray(kanji_drawing(char, 580, 8.0).gray).save(p)
    main(["plan", str(p), "--json"])
    assert len(json.loads(capsys.readouterr().out)["strokes"]) == default
    main(["plan", str(p), "--json", option, "learned"])
    assert len(json.loads(capsys.readouterr().out)["strokes"]) == learned


def test_demo_runs_the_loop_on_the_bundled_drawing(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--out", str(tmp_path / "demo"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["terminated"] and 3 <= info["iterations"] <= 10  # the thesis needed 7
    assert info["final"]["junctions_connected"] == info["final"]["junctions_total"] >= 10
    plan = DrawingPlan.load(Path(info["run_dir"]) / "iter_01" / "plan.json")
    assert plan.image_shape == (580, 580) and len(plan.strokes) >= 10
    ET.parse(info["preview"])
    assert Path(info["montage"]).is_file()


def test_tablet_recordings_keep_the_writers_order_unless_asked(tmp_path: Path, capsys, monkeypatch) -> None:
    import types as _types

    from planners.types import Stroke

    def fake_plan_from_file(path):
        # three strokes written right to left, the middle one bottom-up
        strokes = [Stroke(0, [[90, 10], [90, 50]]), Stroke(1, [[50, 50], [50, 10]]),
                   Stroke(2, [[10, 10], [10, 50]])]
        return DrawingPlan((64, 100), 1.0, strokes, source=str(path))

    mod = _types.ModuleType("planners.inkml")
    mod.plan_from_file = fake_plan_from_file
    monkeypatch.setitem(sys.modules, "planners.inkml", mod)
    p = tmp_path / "pen.csv"
    p.write_text("x,y\n")
    assert main(["plan", str(p), "--json"]) == 0
    rec = json.loads(capsys.readouterr().out)
    firsts = [s["points"][0] for s in rec["strokes"]]
    assert firsts == [[90, 10], [50, 50], [10, 10]]  # untouched
    assert main(["plan", str(p), "--json", "--order", "best"]) == 0
    rec = json.loads(capsys.readouterr().out)
    # reordered for travel, but no stroke reversed: directions carry meaning
    got = {tuple(s["points"][0]) for s in rec["strokes"]}
    assert got == {(90, 10), (50, 50), (10, 10)}
    assert rec["pen_up_px"] < 40 + 40 + 1e-6


def _strip_timing(obj):
    """The plan with its timing fields (``seconds``) removed, recursively."""
    if isinstance(obj, dict):
        return {k: _strip_timing(v) for k, v in obj.items() if k != "seconds"}
    if isinstance(obj, list):
        return [_strip_timing(v) for v in obj]
    return obj


def test_plan_is_byte_identical_under_different_load_with_a_huge_time_budget(tmp_path: Path) -> None:
    # forty dashes and ticks on a page: the best solver's iterated local search runs (n >= 8)
    import subprocess

    from planners.ground_truth import render

    rng = np.random.default_rng(11)
    lines = []
    for _ in range(40):
        p = rng.uniform(30, 370, 2)
        a = rng.uniform(0, np.pi)
        lines.append(np.array([p, p + 18 * np.array([np.cos(a), np.sin(a)])]))
    img = tmp_path / "page.png"
    Image.fromarray(render(lines, (400, 400), 4.0)).save(img)
    cfg = tmp_path / "planner.yaml"
    cfg.write_text("order:\n  time_budget_s: 3600\n", encoding="utf-8")
    outs = []
    for loaded in (False, True):
        burner = None
        if loaded:  # a second process spinning on the CPU while the solver runs
            burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        try:
            out = tmp_path / f"plan{int(loaded)}.json"
            assert main(["plan", str(img), "--config", str(cfg), "--out", str(out), "--seed", "5"]) == 0
        finally:
            if burner is not None:
                burner.kill()
                burner.wait()
        outs.append(json.loads(out.read_text(encoding="utf-8")))
    assert outs[0]["meta"]["order"]["kicks"] > 0 and "time_capped" not in outs[0]["meta"]["order"]
    assert len(outs[0]["strokes"]) >= 30
    a, b = (json.dumps(_strip_timing(o), sort_keys=True).encode() for o in outs)
    assert a == b
