"""One logged episode of a policy: what ``robodraw run`` and ``robodraw demo`` do."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from agents.policy import Policy
from agents.run_log.record import RunLog
from planners.types import Drawing
from robodraw_core.errors import InputError


def _policy_state(policy: Policy) -> dict[str, Any] | None:
    """A memoryful policy's state (``get_state``), or None for a memoryless one."""
    get = getattr(policy, "get_state", None)
    return get() if callable(get) else None


def run_logged(env: Any, policy: Policy, drawing: Drawing, run_dir: str | Path, seed: int,
               meta: dict[str, Any] | None = None, resume: bool = False,
               progress: Any = None) -> dict[str, Any]:
    """Run until accepted or truncated, writing every execution to ``run_dir`` as it finishes.

    With ``resume``, an interrupted run in ``run_dir`` continues after its last complete
    execution (same seed and drawing; nothing finished is executed again). An aborted
    execution is never acted on: the run resumes from the last execution that was assessed
    (or from the preliminary scheme), and the executions after it are numbered past the
    aborted ones, whose files are kept.
    """
    log = RunLog(run_dir)
    u = env.unwrapped
    policy.reset()
    state = None
    offset = 0  # run index − env count: the aborted executions a resume steps over
    if resume:
        old = log.meta()
        if int(old.get("seed", seed)) != seed:
            raise InputError(f"{run_dir}: was started with --seed {old.get('seed')}, not {seed}")
        state = log.resume_state()
        offset = log.index_offset()
    if state is None:
        if offset == 0:
            log.start({"seed": seed, "drawing": drawing.source, **(meta or {}),
                       "env_config": asdict(u.config)}, drawing.ink)
        # (after an aborted first execution the run starts again from the preliminary
        # scheme; the aborted one keeps its index and files)
        obs, info = env.reset(seed=seed, options={"drawing": drawing})
        log.record(info["executions"] + offset, env, info, None, _policy_state(policy))
    else:
        obs, info = env.reset(seed=seed, options={"drawing": drawing, "resume": state})
        if state.get("policy") is not None and hasattr(policy, "set_state"):
            policy.set_state(state["policy"])
    if progress:
        progress(info)
    if state is None:  # the first execution may end the run: accepted, aborted, budget 1
        terminated, truncated = bool(info.get("terminated")), bool(info.get("truncated"))
    else:  # resumed after the last assessed execution (the aborted ones after it are skipped)
        terminated = log.entries()[-1].get("reason") == "accepted"
        truncated = info["executions"] >= u.config.max_iterations
    while not (terminated or truncated):
        action = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        log.record(info["executions"] + offset, env, info, action, _policy_state(policy))
        if progress:
            progress(info)
    entries = log.entries()
    summary = {
        "iterations": len(entries),
        "terminated": entries[-1].get("reason") == "accepted",
        "reason": entries[-1].get("reason", ""),
        "final": {k: entries[-1][k] for k in ("iou", "f1", "thickness_ratio", "junctions_connected",
                                              "junctions_total", "ends_covered", "ends_total", "z_mm")}
        | {k: entries[-1][k] for k in ("f1_tolerant", "faithful", "width_error",
                                       "centreline_p95_mm", "ends_reached", "ends_free")
           if entries[-1].get(k) is not None},
        "per_iteration": [{k: e[k] for k in ("index", "z_mm", "iou", "f1", "thickness_ratio",
                                             "junctions_connected", "junctions_total", "accepted")}
                          for e in entries],
    }
    if "twin_executions" in info:  # rehearsals on the brush twin, apart from the real ones
        summary["twin_executions"] = int(info["twin_executions"])
        for k in ("twin_refused",):
            if k in info:
                summary[k] = info[k]
    paths = log.finish(summary)
    summary["run_dir"] = str(log.dir)
    summary.update({k: str(v) for k, v in paths.items()})
    return summary
