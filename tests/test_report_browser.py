"""The report in a real browser (headless Chromium): it renders, and the controls step through."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from agents.reports.browser import Browser, find_browser, screenshot
from agents.reports.run_page import write_run_report
from agents.rule import RulePolicy
from agents.run_log.loop import run_logged
from robodraw.cli import main

pytestmark = pytest.mark.skipif(
    find_browser() is None,
    reason="no Chromium on this machine (.ci/run installs Debian's 'chromium'; or apt-get install "
           "chromium, or set ROBODRAW_BROWSER)")

VISIBLE = "[...document.querySelectorAll('section.execution')].filter(s => !s.hidden).map(s => s.id)"


@pytest.fixture(scope="module")
def report(tmp_path_factory, small_drawing) -> Path:
    d = tmp_path_factory.mktemp("browser") / "run"
    env = gym.make("robodraw/Draw-v0", max_iterations=3, min_iou=1.0)
    run_logged(env, RulePolicy(), small_drawing, d, seed=5)
    return write_run_report(d)


def _not_blank(png: Path) -> np.ndarray:
    img = cv2.imread(str(png), cv2.IMREAD_COLOR)
    assert img is not None and img.shape[0] > 100 and img.shape[1] > 100
    ink = (img.min(axis=2) < 200).mean()
    assert ink > 0.02, f"screenshot is {ink:.1%} non-white: blank?"
    packed = (img[..., 0].astype(np.int32) << 16) | (img[..., 1].astype(np.int32) << 8) | img[..., 2]
    assert len(np.unique(packed)) > 50  # text, images and charts, not one fill
    return img


def test_screenshot_is_not_blank_and_the_fragment_selects_an_execution(report, tmp_path):
    a = _not_blank(screenshot(report, tmp_path / "a.png", fragment="exec=1", width=1100, height=1500))
    b = _not_blank(screenshot(report, tmp_path / "b.png", fragment="exec=3", width=1100, height=1500))
    assert a.shape == b.shape
    diff = (np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 30).mean()
    assert diff > 0.005, "execution 1 and 3 render the same page"


def test_keys_slider_and_buttons_step_through_executions(report, tmp_path):
    with Browser(1100, 1200) as b:
        b.open(report.resolve().as_uri() + "#exec=1")
        assert b.eval("document.body.dataset.current") == "1"
        assert b.eval(VISIBLE) == ["exec-1"]
        first = _not_blank(b.screenshot(tmp_path / "k1.png"))
        b.key("ArrowRight", 39)  # a real key press on the page
        assert b.eval("document.body.dataset.current") == "2"
        assert b.eval(VISIBLE) == ["exec-2"]
        assert b.eval("location.hash") == "#exec=2"  # a link to what is shown
        second = _not_blank(b.screenshot(tmp_path / "k2.png"))
        assert (np.abs(first.astype(int) - second.astype(int)).max(axis=2) > 30).mean() > 0.005
        b.key("ArrowRight", 39)
        b.key("ArrowRight", 39)  # past the end stays at the last
        assert b.eval(VISIBLE) == ["exec-3"]
        b.key("Home", 36)
        assert b.eval(VISIBLE) == ["exec-1"]
        # the slider: focused, the arrow key moves it and the page follows (once, not twice)
        b.eval("document.getElementById('exec-slider').focus()")
        b.key("ArrowRight", 39)
        assert b.eval("document.getElementById('exec-slider').value") == "1"
        assert b.eval(VISIBLE) == ["exec-2"]
        b.eval("document.getElementById('exec-prev').click()")
        assert b.eval(VISIBLE) == ["exec-1"]
        # the progress charts mark the shown execution
        assert b.eval("[...document.querySelectorAll('.xmark.on')].map(m => m.dataset.i)") == ["1"] * 4


def test_cli_screenshot_stays_small(report, tmp_path, capsys):
    png = tmp_path / "shot.png"
    assert main(["report", str(report.parent), "--screenshot", str(png), "--execution", "2", "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert Path(res["screenshot"]) == png
    _not_blank(png)
    assert png.stat().st_size < 200_000
