"""Thesis case 1 (§5.3) replicated in the sim: the rule at the thesis's settings, per execution.

The thesis's robot drew its 26-junction line drawing with Δz = −0.3 mm and Δl = 3 px and
connected 0 junctions at the 2nd execution, 11 at the 3rd, 25 at the 4th (junction 8, connected
before, reopened: pressing harder strengthens the offset effect), all 26 at the 5th, and was
accepted at the 7th (z = −1.8 mm). ``replicate`` runs the same rule on a drawing over several
seeds (a fresh brush, paper and camera pose each) and reports the same sequence as fractions,
with the median over seeds and whether any junction reopened.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# thesis case 1: connected junctions / 26 at executions 1..7, z per execution, accepted at 7
THESIS_CONNECTED = (None, 0 / 26, 11 / 26, 25 / 26, 26 / 26, 26 / 26, 26 / 26)
THESIS_Z = (0.0, -0.3, -0.6, -0.9, -1.2, -1.5, -1.8)
THESIS_ACCEPTED_AT = 7


@dataclass
class EpisodeTrace:
    seed: int
    connected: list[float] = field(default_factory=list)  # fraction per execution
    thickness: list[float] = field(default_factory=list)
    z: list[float] = field(default_factory=list)
    f1: list[float] = field(default_factory=list)
    reopened: list[list[int]] = field(default_factory=list)  # junction ids per execution
    accepted_at: int | None = None
    brush: str = ""
    paper: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "connected": [round(c, 4) for c in self.connected],
                "thickness": [round(t, 4) for t in self.thickness],
                "z": [round(v, 3) for v in self.z], "f1": [round(v, 4) for v in self.f1],
                "reopened": self.reopened, "accepted_at": self.accepted_at,
                "brush": self.brush, "paper": self.paper}


def run_case(drawing: Any, seeds: list[int], env_id: str = "robodraw/Draw-v0",
             max_iterations: int = 10, dz_step_mm: float = -0.3, dl_step_px: float = 3.0,
             **env_kwargs: Any) -> list[EpisodeTrace]:
    """The thesis's rule (Δz, Δl) on ``drawing`` for each seed; one trace per episode."""
    import gymnasium as gym

    import robodraw_env  # noqa: F401  (registers the ids)
    from agents.evaluation.runner import run_episode
    from agents.rule import RulePolicy

    env = gym.make(env_id, max_iterations=max_iterations, **env_kwargs)
    u = env.unwrapped
    traces = []
    try:
        for seed in seeds:
            policy = RulePolicy.for_env(env, dz_step_mm=dz_step_mm, dl_step_px=dl_step_px)
            tr = EpisodeTrace(seed)
            prev: dict[int, bool] = {}

            def trace(k: int, obs: Any, info: dict[str, Any], tr: EpisodeTrace = tr,
                      prev: dict[int, bool] = prev) -> None:
                if k == 1:  # this episode's brush and paper, drawn at reset
                    ep = u.executor.episode
                    tr.brush = getattr(ep, "brush_name", "")
                    tr.paper = getattr(ep, "paper_name", "")
                a = u.assessment
                conn = a.junction_connected
                tr.connected.append(float(np.mean(list(conn.values()))) if conn else 1.0)
                tr.thickness.append(float(a.thickness_ratio))
                tr.z.append(float(u.plan.z_offset_mm))
                tr.f1.append(float(a.f1))
                tr.reopened.append(sorted(j for j, ok in conn.items() if prev.get(j) and not ok))
                prev.clear()
                prev.update(conn)

            row = run_episode(env, policy, seed, drawing, on_step=trace)
            if row["success"]:
                tr.accepted_at = row["iterations"]
            traces.append(tr)
    finally:
        env.close()
    return traces


def summarize(traces: list[EpisodeTrace], n_exec: int = 8) -> dict[str, Any]:
    """Median connected fraction per execution (an episode that ended carries its last value
    on), median execution of acceptance, and which seeds had a junction reopen."""
    table = []
    for k in range(n_exec):
        vals = [t.connected[min(k, len(t.connected) - 1)] for t in traces if t.connected]
        z = [t.z[min(k, len(t.z) - 1)] for t in traces if t.z]
        th = [t.thickness[min(k, len(t.thickness) - 1)] for t in traces if t.thickness]
        table.append({"execution": k + 1,
                      "connected_median": float(np.median(vals)) if vals else None,
                      "connected_min": float(np.min(vals)) if vals else None,
                      "connected_max": float(np.max(vals)) if vals else None,
                      "z_median": float(np.median(z)) if z else None,
                      "thickness_median": float(np.median(th)) if th else None,
                      "thesis_connected": (THESIS_CONNECTED[k] if k < len(THESIS_CONNECTED)
                                           else 1.0)})
    acc = [t.accepted_at for t in traces]
    acc_ok = [a for a in acc if a is not None]
    return {"per_execution": table,
            "accepted_median": float(np.median(acc_ok)) if acc_ok else None,
            "accepted_fraction": len(acc_ok) / max(len(acc), 1),
            "accepted_at": acc,
            "reopened_seeds": [t.seed for t in traces if any(t.reopened)],
            "thesis_accepted_at": THESIS_ACCEPTED_AT}


def targets_met(summary: dict[str, Any]) -> dict[str, bool]:
    """Whether the sim's defaults fail like the thesis's robot on case 1 (medians over seeds):
    junctions still open at the 2nd execution, most connected by the 4th, all by the 5th–6th,
    accepted at the 6th–8th, and a junction that reopens as the brush presses deeper."""
    c = {row["execution"]: row["connected_median"] for row in summary["per_execution"]}
    acc = summary["accepted_median"]
    return {"exec2<=0.25": c.get(2, 1.0) <= 0.25,
            "exec3_in_0.25-0.7": 0.25 <= c.get(3, 0.0) <= 0.7,
            "exec4>=0.8": c.get(4, 0.0) >= 0.8,
            "all_by_5_or_6": max(c.get(5, 0.0), c.get(6, 0.0)) >= 1.0 - 1e-9,
            "accepted_6_to_8": acc is not None and 6 <= acc <= 8,
            "a_junction_reopens": bool(summary["reopened_seeds"])}


def format_table(summary: dict[str, Any], title: str) -> str:
    rows = [f"{title}", "  exec   thesis  sim median [min–max]   z median  O_r/R_o"]
    for r in summary["per_execution"]:
        th = r["thesis_connected"]
        ths = "   —  " if th is None else f"{th:6.2f}"
        rows.append(f"  {r['execution']:4d}   {ths}  {r['connected_median']:6.2f} "
                    f"[{r['connected_min']:.2f}–{r['connected_max']:.2f}]     "
                    f"{r['z_median']:+6.2f}   {r['thickness_median']:5.2f}")
    rows.append(f"  accepted at (median) {summary['accepted_median']} (thesis 7); "
                f"accepted in {summary['accepted_fraction']:.0%}; per seed {summary['accepted_at']}")
    rows.append(f"  seeds with a junction that reopened: {summary['reopened_seeds']}")
    return "\n".join(rows)
