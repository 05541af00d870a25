"""Node slots: how a plan's junctions and free ends map onto the fixed-size action/observation.

The action has one Δl element per slot and the observation one row per slot, so a drawing
with more nodes than ``j_max`` slots must be handled deliberately: nearby nodes are merged
into shared slots (one action element then elongates every node of its slot), and the number
of merged nodes is reported. Nothing is silently dropped.
"""

from __future__ import annotations

import numpy as np

from planners.types import DrawingPlan
from robodraw_core.errors import ConfigError


def node_slots(plan: DrawingPlan, j_max: int, overflow: str = "merge") -> list[list[int]]:
    """Slots as lists of node ids: junctions first, then free ends, each top→down, left→right."""
    nodes = sorted(plan.junctions, key=lambda j: (j.kind != "junction", round(j.xy[1]), round(j.xy[0]), j.id))
    slots = [[j.id] for j in nodes]
    if len(slots) <= j_max:
        return slots
    if overflow == "error":
        raise ConfigError(f"the plan has {len(slots)} nodes but j_max is {j_max}; raise j_max "
                          "or set node_overflow: merge")
    # agglomerative merge of the closest pair of slots (by centroid) until they fit
    xy = {j.id: j.xy for j in nodes}
    cent = [np.mean([xy[i] for i in s], axis=0) for s in slots]
    while len(slots) > j_max:
        c = np.asarray(cent)
        d = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=2)
        np.fill_diagonal(d, np.inf)
        a, b = np.unravel_index(int(np.argmin(d)), d.shape)
        a, b = min(a, b), max(a, b)
        slots[a] = slots[a] + slots[b]
        cent[a] = np.mean([xy[i] for i in slots[a]], axis=0)
        del slots[b], cent[b]
    return slots
