"""The loop commands: run/evaluate print the contract's JSON; bad input is one clear line."""

from __future__ import annotations

import json

import cv2
import numpy as np

from robodraw.cli import main


def test_run_json_and_run_dir(tmp_path, capsys, small_drawing):
    img = tmp_path / "d.png"
    cv2.imwrite(str(img), np.where(small_drawing.ink, 0, 255).astype(np.uint8))
    out = tmp_path / "run"
    rc = main(["run", str(img), "--policy", "rule", "--env-id", "robodraw/DrawTrain-v0",
               "--max-iterations", "3", "--out", str(out), "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert 1 <= res["iterations"] <= 3 and "terminated" in res
    for key in ("iou", "thickness_ratio", "junctions_connected", "junctions_total"):
        assert key in res["final"]
    for i in range(1, res["iterations"] + 1):
        d = out / f"iter_{i:02d}"
        assert {"plan.json", "rectified.png", "overlap.png", "assessment.json"} <= {p.name for p in d.iterdir()}
    assert (out / "montage.png").is_file() and (out / "progress.png").is_file()
    # a second run into the same directory is refused rather than overwriting it
    assert main(["run", str(img), "--env-id", "robodraw/DrawTrain-v0", "--out", str(out)]) == 2
    assert "already holds a run" in capsys.readouterr().err


def test_evaluate_json(capsys):
    rc = main(["evaluate", "--policy", "rule", "--episodes", "2", "--env-id", "robodraw/DrawTrain-v0",
               "--max-iterations", "3", "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["policy"] == "rule" and res["episodes"] == 2 and len(res["per_episode"]) == 2
    assert 0.0 <= res["success_rate"] <= 1.0 and 0.0 <= res["mean_final_iou"] <= 1.0


def test_bad_inputs_are_one_line_errors(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.png"), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing.png" in err and len(err.splitlines()) == 1
    assert main(["evaluate", "--policy", "nonsense", "--episodes", "1",
                 "--env-id", "robodraw/DrawTrain-v0"]) == 2
    assert "--policy" in capsys.readouterr().err
    assert main(["run", "--backend", "hardware", "--out", str(tmp_path / "h")]) == 2
    assert "hardware" in capsys.readouterr().err
