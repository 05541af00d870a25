"""Does the brush fitted to the thesis's cases transfer? The rule on dense drawings it never saw.

A fit that only moves the three cases' numbers is not the goal: the same rule, at the steps
of the case whose scale a drawing has, runs on dense characters that no fit and no tuning
looked at (the test split of the evaluation characters with the most strokes), small like
case 2 (0.12 mm/px, 1.1 mm lines) and large like case 1 (0.3 mm/px, 1.5 mm lines), and the
same trajectory figures are reported: the fraction accepted within the budget, the execution
of acceptance and z there, and the junctions connected per execution.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.evaluation.replicate import connected_median, run_case
from agents.evaluation.thesis_cases import CASES
from planners.types import Drawing

# the test split's characters of the evaluation set with 8 strokes or more (KanjiVG counts)
UNSEEN_CHARS = "議織様森魚馬飛東"


@dataclass(frozen=True)
class Scale:
    """A drawing size like one of the thesis's cases, drawn with that case's steps."""

    name: str
    case: int
    size_px: int
    mm_per_px: float
    line_width_px: float


SCALES: dict[str, Scale] = {
    "small": Scale("small", 2, 340, 0.12, 9.0),  # a 4 cm character, like one of 親情
    "large": Scale("large", 1, 580, 0.3, 5.0),  # a 17.4 cm character, like the pavilion
}


def unseen_drawing(char: str, scale: Scale) -> Drawing:
    """A KanjiVG character as uniform lines at ``scale``."""
    from planners.ground_truth import kanji_drawing

    return kanji_drawing(char, scale.size_px, scale.line_width_px).drawing(1.0 / scale.mm_per_px)


def run_unseen(chars: str = UNSEEN_CHARS, scales: Sequence[str] = ("small", "large"),
               seeds: Sequence[int] = (0, 1), max_iterations: int = 10,
               sim_config: Any = None) -> dict[str, Any]:
    """Every character at every scale over ``seeds``: per scale and overall, the fraction
    accepted, the median execution of acceptance and z there, connected per execution."""
    out: dict[str, Any] = {"chars": chars, "seeds": list(seeds), "scales": {}}
    every: list[Any] = []
    for name in scales:
        sc = SCALES[name]
        c = CASES[sc.case]
        traces = []
        for ch in chars:
            tr = run_case(unseen_drawing(ch, sc), list(seeds), max_iterations=max_iterations,
                          dz_step_mm=c.dz_step_mm, dl_step_px=c.dl_step_px, sim_config=sim_config)
            for t in tr:
                t.brush = f"{ch} {t.brush}"
            traces += tr
        out["scales"][name] = {"case_steps": sc.case, "mm_per_px": sc.mm_per_px,
                               "line_width_mm": round(sc.line_width_px * sc.mm_per_px, 3),
                               **_figures(traces, max_iterations)}
        every += traces
    out["overall"] = _figures(every, max_iterations)
    return out


def _figures(traces: list[Any], max_iterations: int) -> dict[str, Any]:
    acc = [t.accepted_at for t in traces]
    ok = [a for a in acc if a is not None]
    z = [t.z_accepted for t in traces if t.z_accepted is not None]
    conn = [connected_median(traces, k) for k in range(max_iterations)]
    return {"episodes": len(acc), "accepted": len(ok),
            "accepted_fraction": len(ok) / max(len(acc), 1),
            "accepted_median": float(np.median(ok)) if ok else None,
            "z_accepted_median": float(np.median(z)) if z else None,
            "connected_median": [round(v, 3) for v in conn],
            "never_accepted": [t.brush for t in traces if t.accepted_at is None]}
