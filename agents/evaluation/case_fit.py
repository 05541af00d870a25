"""Fit the simulated brush to the thesis's three case studies at once (CMA-ES, no gradients).

What is fitted: a few of the tuft's physical constants (friction, the hair tips' preload,
the friction's growth with depth, the paper's viscous drag) and, optionally, the robot's
speed law (``feed_px_s``: a robot that streams the drawing's points at a fixed rate). To
what: each case's execution of acceptance and z there, and the junctions connected per
execution where the thesis gives them, with the rule at the thesis's steps on the bundled
case drawings. The seeds used here are not the ones ``robodraw replicate`` reports on
(tune on one set of brushes, papers and views, report on another).

The objective is deterministic for given seeds (common random numbers), but integer-valued
in places (an execution count), which is why a population method is used, not a simplex.
Every evaluation is appended to a JSON-lines log as it finishes, so an interrupted fit loses
at most the candidates in flight.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.replicate import connected_median, run_case
from agents.evaluation.thesis_cases import CASES, ThesisCase


@dataclass(frozen=True)
class FitParam:
    """A fitted constant of ``BrushConfig`` and its physically sensible range (log scale)."""

    name: str
    lo: float
    hi: float

    def from_unit(self, u: float) -> float:
        return float(np.exp(np.log(self.lo) + float(np.clip(u, 0.0, 1.0))
                            * (np.log(self.hi) - np.log(self.lo))))

    def to_unit(self, v: float) -> float:
        return float((np.log(v) - np.log(self.lo)) / (np.log(self.hi) - np.log(self.lo)))


TUFT_PARAMS: tuple[FitParam, ...] = (
    FitParam("friction_coeff", 0.05, 0.8),
    FitParam("preload_N", 0.02, 0.3),
    FitParam("normal_stiffness_N_mm", 0.01, 0.2),
    FitParam("drag_Ns_m_per_mm", 0.03, 5.0),
)
SPEED_PARAM = FitParam("feed_px_s", 15.0, 250.0)
# not a brush constant: how far below case 1's z = 0 the "pressed more" z = 0 of cases 2 and 3
# lies (ThesisCase.z_datum_mm)
DATUM_PARAM = FitParam("z_datum_mm", 0.01, 0.8)


def sim_config_with(values: dict[str, float], base: Any = None) -> Any:
    """``base`` (default: the sim's defaults) with the brush constants in ``values``."""
    from robodraw_env.sim.config import SimConfig

    base = base or SimConfig()
    return replace(base, brush=replace(base.brush, **values))


def case_sim_config(c: ThesisCase, sim_config: Any = None, z_datum_mm: float | None = None
                    ) -> Any:
    """The sim as the thesis's robot was set up for case ``c``: its z = 0 ``z_datum_mm``
    (default: the case's) below the height where the hair tips touch."""
    from robodraw_env.sim.config import SimConfig

    d = c.z_datum_mm if z_datum_mm is None else z_datum_mm
    if sim_config is None and d == 0.0:
        return None
    base = sim_config or SimConfig()
    return replace(base, brush=replace(base.brush, touch_mm=base.brush.touch_mm + d))


def run_thesis_case(c: ThesisCase, seeds: Sequence[int], sim_config: Any = None,
                    max_iterations: int = 10, z_datum_mm: float | None = None) -> list[Any]:
    """The rule at the case's steps on its drawing, one trace per seed."""
    return run_case(c.load(), list(seeds), max_iterations=max_iterations,
                    dz_step_mm=c.dz_step_mm, dl_step_px=c.dl_step_px,
                    sim_config=case_sim_config(c, sim_config, z_datum_mm))


def case_loss(c: ThesisCase, traces: Sequence[Any], max_iterations: int = 10,
              junction_weight: float = 4.0) -> dict[str, float]:
    """How far the episodes are from the thesis on this case, term by term.

    Never accepted counts as accepted two executions after the budget; the execution of
    acceptance is scored by its median and mean over seeds (the target is the median, the
    mean keeps the landscape from being flat between integers), z at acceptance in units of
    one Δz step, and the connected fraction where the thesis gives it."""
    acc = np.array([t.accepted_at if t.accepted_at is not None else max_iterations + 2
                    for t in traces], float)
    z_acc = [t.z_accepted for t in traces if t.z_accepted is not None]
    z_term = (((np.median(z_acc) - c.z_accepted_mm) / abs(c.dz_step_mm)) ** 2
              if z_acc else 4.0)
    traj = 0.0
    for k, want in enumerate(c.connected):
        if want is None:
            continue
        traj += junction_weight * (connected_median(traces, k) - want) ** 2
    out = {"accepted": float((np.median(acc) - c.accepted_at) ** 2
                             + 0.5 * (acc.mean() - c.accepted_at) ** 2),
           "z": float(z_term), "junctions": float(traj)}
    out["total"] = float(sum(out.values()))
    return out


def evaluate(values: dict[str, float], seeds: Sequence[int], cases: Sequence[int] = (1, 2, 3),
             max_iterations: int = 10, base: Any = None, junction_weight: float = 4.0
             ) -> dict[str, Any]:
    """Every case with the brush constants ``values`` (and ``z_datum_mm``, for the cases that
    pressed more at z = 0): per-case loss terms and outcomes."""
    brush = {k: v for k, v in values.items() if k != DATUM_PARAM.name}
    datum = values.get(DATUM_PARAM.name)
    cfg = sim_config_with(brush, base)
    per: dict[str, Any] = {}
    for n in cases:
        c = CASES[n]
        d = None if datum is None else (datum if c.pressed_at_zero else 0.0)
        traces = run_thesis_case(c, seeds, cfg, max_iterations, z_datum_mm=d)
        loss = case_loss(c, traces, max_iterations, junction_weight)
        acc = [t.accepted_at for t in traces]
        per[str(n)] = {"loss": loss, "accepted_at": acc,
                       "z_at_acceptance": [t.z_accepted for t in traces],
                       "connected_median": [connected_median(traces, k)
                                            for k in range(max_iterations)]}
    return {"values": values, "cases": per,
            "loss": float(sum(p["loss"]["total"] for p in per.values()))}


def _evaluate_job(job: tuple[dict[str, float], list[int], list[int], int, float]
                  ) -> dict[str, Any]:
    values, seeds, cases, max_iterations, weight = job
    return evaluate(values, seeds, cases, max_iterations, junction_weight=weight)


def fit(seeds: Sequence[int], params: Sequence[FitParam] = TUFT_PARAMS, *,
        fixed: dict[str, float] | None = None, budget: int = 48, popsize: int = 6,
        sigma0: float = 0.25, seed: int = 0, workers: int = 1, max_iterations: int = 10,
        junction_weight: float = 4.0, start: dict[str, float] | None = None,
        log_path: str | Path | None = None) -> dict[str, Any]:
    """CMA-ES over ``params`` (in the unit cube of their log ranges), from the defaults.

    ``fixed`` brush constants are set for every candidate. Returns the best candidate, its
    per-case outcome and loss terms, and the settings of the fit."""
    import cma

    from robodraw_env.sim.config import BrushConfig

    fixed = dict(fixed or {})
    defaults = BrushConfig()
    def start_at(p: FitParam) -> float:
        if start and p.name in start:
            return float(np.clip(p.to_unit(start[p.name]), 0.0, 1.0))
        if p.name == DATUM_PARAM.name:
            return 0.5
        v = float(fixed.get(p.name, getattr(defaults, p.name)))
        if p.name == "feed_px_s" and v <= 0:  # today's speed, at the default 0.3 mm/px
            v = defaults.feed_mm_s / 0.3
        return float(np.clip(p.to_unit(v), 0.0, 1.0))

    x0 = [start_at(p) for p in params]
    es = cma.CMAEvolutionStrategy(x0, sigma0, {"bounds": [0.0, 1.0], "popsize": popsize,
                                               "seed": seed + 1, "verbose": -9})
    log = Path(log_path) if log_path else None
    if log:
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text("")
    best: dict[str, Any] | None = None
    n_eval, t0 = 0, time.time()
    pool = None
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers)
    try:
        while n_eval < budget and not es.stop():
            xs = es.ask()
            cands = [{**fixed, **{p.name: round(p.from_unit(u), 5) for p, u in zip(params, x)}}
                     for x in xs]
            jobs = [(v, list(seeds), [1, 2, 3], max_iterations, junction_weight) for v in cands]
            results = list(pool.map(_evaluate_job, jobs)) if pool else [_evaluate_job(j) for j in jobs]
            es.tell(xs, [r["loss"] for r in results])
            for r in results:
                n_eval += 1
                r["evaluation"] = n_eval
                r["seconds"] = round(time.time() - t0, 1)
                if log:
                    with log.open("a") as f:
                        f.write(json.dumps(r) + "\n")
                if best is None or r["loss"] < best["loss"]:
                    best = r
    finally:
        if pool:
            pool.shutdown()
    assert best is not None
    return {"best": best, "evaluations": n_eval, "seconds": round(time.time() - t0, 1),
            "settings": {"seeds": list(seeds), "params": [asdict(p) for p in params],
                         "fixed": fixed, "budget": budget, "popsize": popsize,
                         "sigma0": sigma0, "seed": seed, "max_iterations": max_iterations,
                         "junction_weight": junction_weight, "start": start,
                         "optimiser": "CMA-ES (pycma), bounds = the params' log ranges"}}
