"""The state of one drawing episode: what the env carries from one execution to the next."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planners.types import Drawing, DrawingPlan
from robodraw_env.executor import Execution
from robodraw_env.task import NodeStatus, node_status


@dataclass
class Episode:
    """One episode, from ``reset`` to its end.

    ``H`` is the homography captured → reference found on the episode's first execution (the
    camera does not move within an episode) and ``rectification`` the result that found it.
    ``history`` holds (z mm, executed/target width) per assessed execution: the observation's
    "execution before" needs the previous one. ``calibration`` is the start-depth calibration,
    when ``z_start="calibrated"``. ``stroke_slots`` are the strokes that stroke-level
    corrections reach (the first ``s_max`` in execution order).
    """

    drawing: Drawing
    plan: DrawingPlan
    slots: list[list[int]]
    stroke_slots: list[int] = field(default_factory=list)  # stroke id per stroke slot
    calibration: dict[str, Any] | None = None
    H: np.ndarray | None = None
    rectification: Any = None
    executions: int = 0
    quality: float = 0.0
    assessment: Any = None
    rectified: np.ndarray | None = None
    last_execution: Execution | None = None
    history: list[tuple[float, float]] = field(default_factory=list)
    _status: tuple[Any, NodeStatus] | None = field(default=None, init=False, repr=False,
                                                    compare=False)

    def node_status(self) -> NodeStatus:
        """Node id → (ok, gap px) of the current assessment, computed once per assessment:
        the observation, the overlap picture and the run log all ask for it."""
        if self._status is None or self._status[0] is not self.assessment:
            self._status = (self.assessment, node_status(self.plan, self.assessment))
        return self._status[1]
