"""How an episode ends is decided in one place, the first execution included: a run accepted
or aborted at its first execution stops there, in every runner."""

from __future__ import annotations

import json

import numpy as np

from agents.evaluation.runner import run_episode
from agents.rule import RulePolicy
from agents.run_log.loop import run_logged
from planners.types import Drawing, DrawingPlan
from robodraw_env.env import RoboDrawEnv
from robodraw_env.executor import Execution


def _drawing() -> Drawing:
    import cv2

    img = np.full((160, 160), 255, np.uint8)
    cv2.line(img, (20, 80), (140, 80), 0, 5)
    cv2.line(img, (80, 20), (80, 80), 0, 5)  # a T junction
    cv2.line(img, (40, 30), (40, 140), 0, 5)  # a cross
    return Drawing(ink=img < 128, gray=img, source="t-and-cross")


class PerfectExecutor:
    """Draws the target exactly: the thesis's criterion accepts it at once."""

    calibration_rectification = "oracle"

    def __init__(self, target: np.ndarray, abort: str = "") -> None:
        self.target, self.abort, self.calls = target, abort, 0

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        self.calls += 1
        ink = self.target.astype(np.float32)
        return Execution(captured=np.where(self.target, 0, 255).astype(np.uint8),
                         layout=None, H_true=np.eye(3), ink=ink,  # type: ignore[arg-type]
                         aborted=bool(self.abort), reason=self.abort)

    def close(self) -> None:
        pass


def _env(ex: PerfectExecutor) -> RoboDrawEnv:
    return RoboDrawEnv(executor=ex, rectification="oracle", render_camera=False,
                       max_iterations=5)


def test_accepted_at_the_first_execution_ends_every_runner(tmp_path) -> None:
    d = _drawing()
    ex = PerfectExecutor(d.ink)
    env = _env(ex)
    _, info = env.reset(seed=0, options={"drawing": d})
    assert info["terminated"] and not info["truncated"] and info["reason"] == "accepted"
    row = run_episode(env, RulePolicy.for_env(env), 0, d)
    assert row["success"] and row["iterations"] == 1 and ex.calls == 2  # one per episode
    summary = run_logged(env, RulePolicy.for_env(env), d, tmp_path / "run", seed=0)
    assert summary["terminated"] and summary["iterations"] == 1
    log = (tmp_path / "run" / "log.jsonl").read_text().splitlines()
    assert len(log) == 1 and json.loads(log[0])["reason"] == "accepted"
    assert ex.calls == 3


def test_an_aborted_first_execution_ends_the_run_with_the_fault_as_its_reason(tmp_path) -> None:
    d = _drawing()
    ex = PerfectExecutor(d.ink, abort="controller went silent; the brush may still be down")
    env = _env(ex)
    row = run_episode(env, RulePolicy.for_env(env), 0, d)
    assert not row["success"] and row["iterations"] == 1 and ex.calls == 1
    assert row["reason"] == "executor aborted: controller went silent; the brush may still be down"
    summary = run_logged(env, RulePolicy.for_env(env), d, tmp_path / "run", seed=0)
    assert not summary["terminated"] and summary["iterations"] == 1 and ex.calls == 2
    assert "the brush may still be down" in summary["reason"]
