"""The executor interface: what the env asks of a backend (simulator or real robot).

One call to :meth:`Executor.execute` is one full execution of a plan on a fresh sheet,
returning the camera's picture of it. The env, the reward and the vision code are the same
for every backend (the panda-gym backend/robot/task split); only the executor changes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from planners.types import DrawingPlan
from robodraw_env.vision.layout import SheetLayout


@dataclass
class Execution:
    """The outcome of one execution.

    ``captured``: the camera image, uint8, (H, W) grey or (H, W, 3) RGB.
    ``layout``: where the registration marks are, in the reference (target-image) frame.
    ``H_true``: ground-truth homography captured → reference px, when the backend knows it
    (the sim does; hardware does not). ``ink``: ground-truth ink coverage in the reference
    frame, float32 [0, 1], same shape as the target (sim only; used by ``oracle`` mode and tests).
    ``aborted``: the execution stopped early (e-stop, safety refusal, lost connection);
    ``reason`` says why. ``info``: backend extras (e.g. tip paths, seconds).
    """

    captured: np.ndarray
    layout: SheetLayout
    H_true: np.ndarray | None = None
    ink: np.ndarray | None = None
    aborted: bool = False
    reason: str = ""
    info: dict[str, Any] = field(default_factory=dict)


#: how a backend's calibration sheet is rectified when it does not say: from the sheet's marks
DEFAULT_CALIBRATION_RECTIFICATION = "dlt"


@runtime_checkable
class Executor(Protocol):
    """A drawing backend. ``rng`` drives all randomness of one execution (paper, noise).

    A backend may set ``calibration_rectification``, the ``method`` its calibration sheet is
    rectified with (``"oracle"`` when it knows the true homography, as the simulator does);
    without it the sheet is rectified from its marks (``"dlt"``). It is optional, not a
    protocol member, so backends written without it remain executors.
    """

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: draw per-episode parameters (brush, paper, camera) from ``rng``."""

    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        """Execute ``plan`` on a fresh sheet and return the camera's view of it."""

    def close(self) -> None:
        """Release hardware or resources."""


def calibration_rectification(executor: Executor) -> str:
    """The rectification ``method`` for ``executor``'s calibration sheet (see :class:`Executor`)."""
    return str(getattr(executor, "calibration_rectification", DEFAULT_CALIBRATION_RECTIFICATION))
