"""The thesis's case studies (§5.3) replicated in the sim: the rule at the thesis's steps.

The thesis's robot drew case 1, its 26-junction line drawing, with Δz = −0.3 mm and Δl = 3 px
and connected 0 junctions at the 2nd execution, 11 at the 3rd, 25 at the 4th (junction 8,
connected before, reopened: pressing harder strengthens the offset effect), all 26 at the 5th,
and was accepted at the 7th (z = −1.8 mm); case 2 (親情, −0.4 mm / 4 px) and case 3 (虎,
−0.3 mm / 3 px) were accepted at the 4th (z = −1.2 and −0.9 mm). ``replicate`` runs the same
rule on a case's drawing over several seeds (a fresh brush, paper and camera pose each) and
reports the junctions connected and z per execution and the execution of acceptance, with
the median and spread over seeds, beside the thesis's numbers (``thesis_cases.CASES``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.evaluation.thesis_cases import CASES, ThesisCase


@dataclass
class EpisodeTrace:
    seed: int
    connected: list[float] = field(default_factory=list)  # fraction per execution
    thickness: list[float] = field(default_factory=list)
    z: list[float] = field(default_factory=list)
    f1: list[float] = field(default_factory=list)
    f1_tolerant: list[float] = field(default_factory=list)  # ink matched within 0.3 mm
    reopened: list[list[int]] = field(default_factory=list)  # junction ids per execution
    accepted_at: int | None = None
    brush: str = ""
    paper: str = ""

    @property
    def z_accepted(self) -> float | None:
        """z of the accepted execution (``None``: never accepted)."""
        return None if self.accepted_at is None else self.z[self.accepted_at - 1]

    def to_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "connected": [round(c, 4) for c in self.connected],
                "thickness": [round(t, 4) for t in self.thickness],
                "z": [round(v, 3) for v in self.z], "f1": [round(v, 4) for v in self.f1],
                "f1_tolerant": [round(v, 4) for v in self.f1_tolerant],
                "reopened": self.reopened, "accepted_at": self.accepted_at,
                "brush": self.brush, "paper": self.paper}


def run_case(drawing: Any, seeds: list[int], env_id: str = "robodraw/Draw-v0",
             max_iterations: int = 10, dz_step_mm: float = -0.3, dl_step_px: float = 3.0,
             sim_config: Any = None, **env_kwargs: Any) -> list[EpisodeTrace]:
    """The thesis's rule (Δz, Δl) on ``drawing`` for each seed; one trace per episode.
    ``sim_config`` (a ``SimConfig``) replaces the env's simulator settings."""
    import gymnasium as gym

    import robodraw_env  # noqa: F401  (registers the ids)
    from agents.evaluation.runner import run_episode
    from agents.rule import RulePolicy

    if sim_config is not None:
        from robodraw_env.sim.sim_executor import SimExecutor

        env_kwargs["executor"] = SimExecutor(sim_config)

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
                tr.f1_tolerant.append(float(a.f1_tolerant))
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


def _at(values: list[float], k: int) -> float:
    """The value at execution k + 1; an episode that ended carries its last value on."""
    return values[min(k, len(values) - 1)]


def connected_median(traces: list[EpisodeTrace], k: int) -> float:
    """Median over episodes of the connected fraction at execution k + 1 (carried on)."""
    return float(np.median([_at(t.connected, k) for t in traces]))


def summarize(traces: list[EpisodeTrace], n_exec: int = 8,
              case: ThesisCase | None = None) -> dict[str, Any]:
    """Median (and range) over seeds of the connected fraction, z and O_r/R_o per execution,
    the execution of acceptance and z there, and which seeds had a junction reopen; beside
    the thesis's numbers of ``case`` (default: case 1)."""
    case = case or CASES[1]
    table = []
    for k in range(n_exec):
        vals = [_at(t.connected, k) for t in traces if t.connected]
        z = [_at(t.z, k) for t in traces if t.z]
        th = [_at(t.thickness, k) for t in traces if t.thickness]
        thesis = case.connected[k] if k < len(case.connected) else 1.0
        table.append({"execution": k + 1,
                      "connected_median": float(np.median(vals)) if vals else None,
                      "connected_min": float(np.min(vals)) if vals else None,
                      "connected_max": float(np.max(vals)) if vals else None,
                      "z_median": float(np.median(z)) if z else None,
                      "thickness_median": float(np.median(th)) if th else None,
                      "thesis_connected": thesis,
                      "thesis_z": round(k * case.dz_step_mm, 3) if k < case.accepted_at else None})
    acc = [t.accepted_at for t in traces]
    acc_ok = [a for a in acc if a is not None]
    z_acc = [t.z_accepted for t in traces if t.z_accepted is not None]
    return {"case": case.number, "per_execution": table,
            "accepted_median": float(np.median(acc_ok)) if acc_ok else None,
            "accepted_range": [min(acc_ok), max(acc_ok)] if acc_ok else None,
            "accepted_fraction": len(acc_ok) / max(len(acc), 1),
            "accepted_at": acc,
            "z_accepted_median": float(np.median(z_acc)) if z_acc else None,
            "z_accepted_range": [float(min(z_acc)), float(max(z_acc))] if z_acc else None,
            "reopened_seeds": [t.seed for t in traces if any(t.reopened)],
            "thesis_accepted_at": case.accepted_at,
            "thesis_z_accepted_mm": case.z_accepted_mm,
            "thesis_account": list(case.account)}


def targets_met(summary: dict[str, Any]) -> dict[str, bool]:
    """The issue's targets for a case (medians over seeds): accepted within one execution of
    the thesis and z there within 0.3 mm of the thesis's. Case 1 also fails like the thesis's
    robot on the way: junctions still open at the 2nd execution, most connected by the 4th,
    all by the 5th–6th, and a junction that reopens as the brush presses deeper."""
    n = summary.get("case", 1)
    acc, z = summary["accepted_median"], summary["z_accepted_median"]
    out = {f"accepted_{summary['thesis_accepted_at']}±1":
           acc is not None and abs(acc - summary["thesis_accepted_at"]) <= 1,
           f"z_at_acceptance_{summary['thesis_z_accepted_mm']:+.1f}±0.3":
           z is not None and abs(z - summary["thesis_z_accepted_mm"]) <= 0.3 + 1e-9}
    if n == 1:
        c = {row["execution"]: row["connected_median"] for row in summary["per_execution"]}
        out.update({"exec2<=0.25": c.get(2, 1.0) <= 0.25,
                    "exec3_in_0.25-0.7": 0.25 <= c.get(3, 0.0) <= 0.7,
                    "exec4>=0.8": c.get(4, 0.0) >= 0.8,
                    "all_by_5_or_6": max(c.get(5, 0.0), c.get(6, 0.0)) >= 1.0 - 1e-9,
                    "a_junction_reopens": bool(summary["reopened_seeds"])})
    return out


def format_table(summary: dict[str, Any], title: str) -> str:
    rows = [f"{title}",
            "  exec   thesis  sim median [min–max]   z thesis  z median  O_r/R_o"]
    for r in summary["per_execution"]:
        th = r["thesis_connected"]
        ths = "   —  " if th is None else f"{th:6.2f}"
        tz = "    —  " if r["thesis_z"] is None else f"{r['thesis_z']:+7.2f}"
        rows.append(f"  {r['execution']:4d}   {ths}  {r['connected_median']:6.2f} "
                    f"[{r['connected_min']:.2f}–{r['connected_max']:.2f}]     {tz}   "
                    f"{r['z_median']:+6.2f}    {r['thickness_median']:5.2f}")
    rng = summary["accepted_range"]
    zr = summary["z_accepted_range"]
    rows.append(f"  accepted at (median) {summary['accepted_median']} "
                f"[{rng[0] if rng else '—'}–{rng[1] if rng else '—'}] "
                f"(thesis {summary['thesis_accepted_at']}); "
                f"accepted in {summary['accepted_fraction']:.0%}; per seed {summary['accepted_at']}")
    zs = "—" if summary["z_accepted_median"] is None else f"{summary['z_accepted_median']:+.2f}"
    zrs = "" if not zr else f" [{zr[0]:+.2f}–{zr[1]:+.2f}]"
    rows.append(f"  z at acceptance (median) {zs} mm{zrs} "
                f"(thesis {summary['thesis_z_accepted_mm']:+.2f} mm)")
    rows.append(f"  seeds with a junction that reopened: {summary['reopened_seeds']}")
    return "\n".join(rows)


def plot_cases(summaries: list[dict[str, Any]], path: str) -> None:
    """One column per case: the connected fraction (sim median and range, thesis points) and
    z per execution (sim median, thesis), the thesis's execution of acceptance marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(summaries), figsize=(4.2 * len(summaries), 6.0),
                             squeeze=False, sharex="col")
    for col, s in enumerate(summaries):
        rows = s["per_execution"]
        k = [r["execution"] for r in rows]
        ax = axes[0][col]
        ax.fill_between(k, [r["connected_min"] for r in rows], [r["connected_max"] for r in rows],
                        alpha=0.25, label="sim range")
        ax.plot(k, [r["connected_median"] for r in rows], "o-", label="sim median")
        tk = [(r["execution"], r["thesis_connected"]) for r in rows
              if r["thesis_connected"] is not None and r["execution"] <= s["thesis_accepted_at"]]
        if tk:
            ax.plot(*zip(*tk), "ks", label="thesis")
        ax.axvline(s["thesis_accepted_at"], color="k", ls=":", lw=1)
        if s["accepted_median"] is not None:
            ax.axvline(s["accepted_median"], color="C0", ls="--", lw=1)
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(f"case {s['case']}")
        ax.set_ylabel("junctions connected")
        ax.legend(fontsize=7, loc="lower right")
        az = axes[1][col]
        az.plot(k, [r["z_median"] for r in rows], "o-", label="sim median")
        tz = [(r["execution"], r["thesis_z"]) for r in rows if r["thesis_z"] is not None]
        az.plot(*zip(*tz), "ks", label="thesis")
        az.set_ylabel("z (mm)")
        az.set_xlabel("execution (dotted: thesis accepts, dashed: sim median)", fontsize=8)
        az.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
