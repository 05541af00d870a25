"""``robodraw stroke``: files written, JSON figures, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from robodraw.cli import main


def _stroke_png(path: Path) -> np.ndarray:
    img = np.full((90, 160), 255, np.uint8)
    cv2.line(img, (20, 30), (140, 60), 0, 14)
    cv2.imwrite(str(path), img)
    return img < 128


def test_stroke_command_writes_the_result(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    ink = _stroke_png(tmp_path / "s.png")
    out = tmp_path / "out"
    rc = main(["stroke", str(tmp_path / "s.png"), "--mode", "single", "--scratch-ga",
               "--generations", "10", "--population", "20", "--out", str(out), "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert res["n_strokes"] == 1 and res["iou"] > 0.8
    s = res["strokes"][0]
    assert len(s["objective"]) == 11 and len(s["points"]) == len(s["z_mm"]) == len(s["pressure"])
    img = cv2.imread(str(out / "stroke.png"), cv2.IMREAD_GRAYSCALE)
    assert img.shape == ink.shape and img[ink].mean() < 100 and img[0, 0] == 255
    for name in ("plan.json", "strokes.json", "objective.png"):
        assert (out / name).is_file()
    plan = json.loads((out / "plan.json").read_text())
    assert len(plan["strokes"]) == 1 and isinstance(plan["strokes"][0]["z_mm"], list)


def test_stroke_command_errors_in_one_line(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["stroke", str(tmp_path / "missing.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("robodraw stroke: error:") and "\n" not in err


def test_stroke_command_splits_a_character(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    img = np.full((140, 140), 255, np.uint8)
    cv2.line(img, (20, 60), (120, 60), 0, 13)
    cv2.line(img, (70, 15), (70, 125), 0, 13)
    cv2.imwrite(str(tmp_path / "cross.png"), img)
    rc = main(["stroke", str(tmp_path / "cross.png"), "--generations", "4", "--population", "16",
               "--template", "water_drop", "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert res["mode"] == "character" and res["n_strokes"] == 2 and res["template"] == "water_drop"
    assert res["iou"] > 0.7
