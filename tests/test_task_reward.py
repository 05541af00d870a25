"""The reward against its definition: quality gain − execution cost (+ acceptance bonus)."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from robodraw_env.env_config import EnvConfig, RewardConfig
from robodraw_env.task import DrawingTask


def _assessment(f1: float, iou: float, connected: list[bool], covered: list[bool]):  # noqa: ANN202
    return SimpleNamespace(f1=f1, iou=iou, junction_connected=dict(enumerate(connected)),
                           end_covered=dict(enumerate(covered)))


@pytest.mark.parametrize("metric", ["f1", "iou"])
def test_reward_is_the_quality_gain_less_the_cost_plus_the_bonus(metric: str) -> None:
    rc = RewardConfig(metric=metric, w_overlap=2.0, w_junctions=0.7, w_ends=0.3,
                      execution_cost=0.11, accept_bonus=0.9)
    task = DrawingTask(EnvConfig(reward=rc))
    before = _assessment(0.5, 0.4, [True, False, False, False], [False, False])
    after = _assessment(0.8, 0.6, [True, True, True, False], [True, False])
    q0, q1 = task.quality(before), task.quality(after)
    overlap = (0.5, 0.8) if metric == "f1" else (0.4, 0.6)
    assert q0 == pytest.approx(2.0 * overlap[0] + 0.7 * 0.25 + 0.3 * 0.0)
    assert q1 == pytest.approx(2.0 * overlap[1] + 0.7 * 0.75 + 0.3 * 0.5)
    assert task.reward(q1, q0, terminated=False) == pytest.approx(q1 - q0 - 0.11)
    assert task.reward(q1, q0, terminated=True) == pytest.approx(q1 - q0 - 0.11 + 0.9)
    # an execution that changes nothing still costs one execution
    assert task.reward(q1, q1, terminated=False) == pytest.approx(-0.11)
    # no junctions or free ends: those terms count as satisfied
    assert task.quality(_assessment(0.8, 0.6, [], [])) == pytest.approx(2.0 * overlap[1] + 1.0)
