"""The thesis's rule-based corrector (§5.2), acting through the env's action space.

- Stroke thickness: while strokes are too thin (O_r/R_o below the threshold — the physically
  consistent form of the thesis's criterion, docs/thesis-errata.md §1) press deeper by a fixed Δz
  (−0.3 mm in case 1). The thesis never over-presses; acceptance here has an upper bound,
  so a too-thick execution lifts the brush by the same step.
- Junctions: elongate by a fixed Δl (3 px) the stroke ends at every disconnected junction.
- Stroke ends: "after all junctions are verified to be connected, elongation of stroke edges
  is then considered": uncovered free ends get Δl once every junction is connected
  (``ends_after_junctions``; off = elongate them at once).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.obs import glob, node_col, with_stroke_tail


@dataclass
class RulePolicy:
    dz_step_mm: float = -0.3
    dl_step_px: float = 3.0
    dz_max_mm: float = 0.6
    dl_max_px: float = 6.0
    ends_after_junctions: bool = True

    @classmethod
    def for_env(cls, env: Any, **kwargs: Any) -> RulePolicy:
        cfg = env.unwrapped.config
        return cls(dz_max_mm=cfg.dz_max_mm, dl_max_px=cfg.dl_max_px, **kwargs)

    def reset(self) -> None:
        return None

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        n = obs["nodes"].shape[0]
        action = np.zeros(1 + n, np.float32)
        if glob(obs, "too_thin") > 0.5:
            action[0] = self.dz_step_mm / self.dz_max_mm
        elif glob(obs, "too_thick") > 0.5:
            action[0] = -self.dz_step_mm / self.dz_max_mm
        present = node_col(obs, "present") > 0.5
        bad = node_col(obs, "ok") < 1.0 - 1e-6
        is_end = node_col(obs, "kind") > 0.5
        all_connected = glob(obs, "connected") >= 1.0 - 1e-6
        elongate = present & bad & (~is_end | all_connected | (not self.ends_after_junctions))
        action[1:][elongate] = self.dl_step_px / self.dl_max_px
        return with_stroke_tail(np.clip(action, -1.0, 1.0), obs)
