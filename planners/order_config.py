"""Settings of the stroke-order solvers, shared by the API and every solver module."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

METHODS = ("preorder", "ce", "best")


@dataclass(frozen=True)
class OrderConfig:
    """Settings of the order solvers."""

    ce_samples: int = field(default=1000, metadata={"range": (10, 1_000_000)})
    ce_rho: float = field(default=0.05, metadata={"range": (0.001, 1.0)})
    ce_alpha: float = field(default=0.8, metadata={"range": (0.0, 1.0)})
    ce_max_iter: int = field(default=300, metadata={"range": (1, 100_000)})
    ce_patience: int = field(default=5, metadata={"range": (1, 1000)})
    """CE stops when the elite threshold γ has not improved for this many iterations."""
    ce_distance: Literal["squared", "plain"] = "squared"
    """Eqn 3.6 as printed (squared) or the plain distance the pen travels."""
    kicks_per_stroke: float = field(default=16.0, metadata={"range": (0.0, 100_000.0)})
    """Kick budget of the ``best`` solver's iterated local search: this × strokes double-bridge
    kicks (at most ``max_kicks``). A count, not a clock, so that the same input and seed give
    the same order on any machine under any load."""
    max_kicks: int = field(default=100_000, metadata={"range": (0, 10_000_000)})
    time_budget_s: float | None = field(default=None, metadata={"range": (0.0, 3600.0)})
    """Optional wall-clock safety cap (off by default). When it ends the search before the kick
    budget, the result depends on the machine: ``meta["order"]["time_capped"]`` says so."""
    max_stall_kicks: int = field(default=3000, metadata={"range": (1, 10_000_000)})
    stall_kicks_per_stroke: int = field(default=8, metadata={"range": (1, 100_000)})
    """After min(max_stall_kicks, this × strokes) kicks without improvement, restart from the
    best tour shaken by a few global double bridges (until the kick budget is spent)."""
    restarts_without_gain: int = field(default=3, metadata={"range": (0, 1_000_000)})
    """Stop early after this many restarts in a row that did not improve the best tour."""
    neighbours: int = field(default=24, metadata={"range": (1, 1000)})
    """Candidate list size of the local search (nearest stroke ends)."""
