"""Pre-compensation: the corrector rehearses on the brush twin before a real execution.

Every real execution costs a sheet, ink and robot time. With ``precompensate: N`` the env
runs the chosen corrector for up to N executions on the twin (a tuft fitted to the real
brush, :mod:`robodraw_env.sim.twin`) — same drawing, same plan, same task — and the real
execution then draws the plan the rehearsal ended with. After every real execution the twin
learns from it: the real capture's line width against the twin's for the same plan gives the
depth the real brush reaches beyond the twin's (:meth:`Rehearsal.learn`), and the next
rehearsal (``rehearse: every``) starts from the real corrector's plan on the corrected twin.

The env knows no policies (it may not import them): the corrector is handed to it with
:meth:`RoboDrawEnv.set_twin`, as an object with the policy protocol's ``reset`` and
``predict``. Twin executions are counted apart; ``executions`` stays the real ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from planners.types import Drawing, DrawingPlan
from robodraw_env.env_config import EnvConfig
from robodraw_env.executor import Executor
from robodraw_env.task import width_ratio

#: the depth the twin may be taught per real execution, and in all (mm): a real width far
#: from the twin's is a failed capture or a different brush, not a depth to learn
MAX_DEPTH_STEP_MM = 0.6
MAX_DEPTH_OFFSET_MM = 1.5


class Corrector(Protocol):
    def reset(self) -> None: ...

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray: ...


@dataclass
class Rehearsed:
    """One rehearsal: the plan it hands over, the twin executions it used, whether the twin
    accepted that plan, and the twin's executed/target width for it."""

    plan: DrawingPlan
    executions: int
    accepted: bool
    width_ratio: float
    reason: str = ""


@dataclass
class Rehearsal:
    """The twin env, its corrector and what the real executions taught it."""

    config: EnvConfig
    twin: Executor
    corrector: Corrector
    budget: int
    make_env: Callable[[EnvConfig, Executor], Any] | None = None  # the env class (no cycle)
    plans: Any = None  # the real env's plan cache, shared (planning is deterministic)
    log: list[dict[str, Any]] = field(default_factory=list)
    _env: Any = None
    _last: Rehearsed | None = None

    def env(self) -> Any:
        if self._env is None:
            if self.make_env is None:
                raise RuntimeError("Rehearsal.make_env: how to build the twin's env is not set")
            cfg = replace(self.config, precompensate=0, rectification="oracle",
                          render_camera=False, max_iterations=max(self.budget, 1))
            self._env = self.make_env(cfg, self.twin)
            if self.plans is not None:
                self._env._plans = self.plans
        return self._env

    @property
    def twin_executions(self) -> int:
        return sum(int(r["twin_executions"]) for r in self.log)

    def rehearse(self, drawing: Drawing, plan: DrawingPlan, before: int) -> Rehearsed:
        """Up to ``budget`` twin executions from ``plan``, stopping at the twin's acceptance;
        the plan of the last twin execution is handed over (``before``: the real execution
        it prepares, for the log)."""
        env = self.env()
        self.corrector.reset()
        obs, info = env.reset(seed=0, options={"drawing": drawing, "plan": plan})
        n, done = 1, bool(info.get("terminated")) or bool(info.get("truncated"))
        while not done and n < self.budget:
            obs, _, term, trunc, info = env.step(self.corrector.predict(obs, deterministic=True))
            n += 1
            done = term or trunc
        ep = env.episode
        out = Rehearsed(ep.plan.copy(), n, bool(info.get("accepted")),
                        width_ratio(ep.assessment), str(info.get("reason", "")))
        self._last = out
        self.log.append({"before_execution": before, "twin_executions": n,
                         "twin_accepted": out.accepted, "twin_f1": float(info.get("f1", 0.0)),
                         "twin_z_mm": float(ep.plan.z_offset_mm),
                         "depth_offset_mm": float(getattr(self.twin, "depth_offset_mm", 0.0))})
        return out

    def learn(self, real_assessment: Any, executed: DrawingPlan) -> float:
        """Teach the twin the depth the real brush reached for the plan it rehearsed: the
        real line width against the twin's, over the twin's width growth with depth. Returns
        the depth step learned (mm; 0 when the real execution is not the rehearsed plan)."""
        last = self._last
        if last is None or not hasattr(self.twin, "depth_offset_mm"):
            return 0.0
        if abs(executed.z_offset_mm - last.plan.z_offset_mm) > 1e-9:
            return 0.0
        target_mm = real_assessment.target_width_px / max(executed.px_per_mm, 1e-9)
        if target_mm <= 0 or last.width_ratio <= 0:
            return 0.0
        dw = (width_ratio(real_assessment) - last.width_ratio) * target_mm
        growth = max(float(getattr(getattr(self.twin, "brush", None), "width_per_mm", 0.9)), 0.1)
        step = float(np.clip(dw / growth, -MAX_DEPTH_STEP_MM, MAX_DEPTH_STEP_MM))
        twin: Any = self.twin
        twin.depth_offset_mm = float(np.clip(twin.depth_offset_mm + step, -MAX_DEPTH_OFFSET_MM,
                                             MAX_DEPTH_OFFSET_MM))
        self.log[-1]["learned_depth_mm"] = step
        return step

    def summary(self) -> dict[str, Any]:
        import copy

        out = {"twin": getattr(self.twin, "name", type(self.twin).__name__),
               "twin_executions": self.twin_executions, "rehearsals": copy.deepcopy(self.log)}
        if getattr(self.twin, "fit", None) is not None:  # a fresh copy in every info
            out["fit"] = copy.deepcopy(self.twin.fit)  # type: ignore[attr-defined]
        return out
