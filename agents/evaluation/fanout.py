"""Fan evaluation episodes out over Ray core: a local cluster by default, or ``--ray ADDRESS``.

Each (policy, seed) episode is one Ray task running :func:`agents.evaluation.compare.run_task`; a worker
keeps the envs and policies it built for its next tasks. Results come back in task order and
each episode is fully determined by its task (seed, drawing, policy), so the records equal an
in-process run's apart from timing. Only Ray core is used (``pip install 'robodraw[cluster]'``):
``ray[rllib]`` would pin an older gymnasium.

On a cluster every worker needs robodraw installed (same version); a model ``.zip`` is shipped
with its task, so it need not be on a shared disk.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from robodraw_core.errors import ConfigError, MissingExtraError, RobodrawError

#: ``--ray`` without an address: a local cluster of this many worker CPUs
LOCAL_CPUS = 2
LOCAL = "local"


def _episode(task: Any) -> dict[str, Any]:
    from agents.evaluation.compare import run_task

    return run_task(task)


def init_ray(address: str | None, num_cpus: int = LOCAL_CPUS) -> tuple[Any, bool]:
    """(ray, started): connect to ``address``, or start a local cluster when it is ``local``/None."""
    try:
        import ray
    except ModuleNotFoundError:
        raise MissingExtraError("ray", "cluster") from None
    if ray.is_initialized():
        return ray, False
    # workers import robodraw from where this process does when that path exists there (a
    # checkout, a shared disk), else their own install; Ray expands ${PYTHONPATH} per worker
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {"env_vars": {"PYTHONPATH": here + os.pathsep + "${PYTHONPATH}"}}
    try:
        if address in (None, "", LOCAL):
            if num_cpus < 1:
                raise ConfigError(f"--ray-cpus: expected >= 1, got {num_cpus}")
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                     object_store_memory=200 * 1024 * 1024, runtime_env=env,
                     configure_logging=True, logging_level="warning")
        else:
            ray.init(address=address, log_to_driver=False, logging_level="warning", runtime_env=env)
    except ConnectionError as exc:
        raise ConfigError(f"--ray {address}: cannot connect to a Ray cluster there ({exc})") from None
    return ray, True


def run_ray(tasks: Sequence[Any], address: str | None = None, num_cpus: int = LOCAL_CPUS,
            progress: Callable[[int], None] | None = None) -> list[dict[str, Any]]:
    """Every task as a Ray task (one CPU each); the records in task order."""
    from dataclasses import replace

    ray, started = init_ray(address, num_cpus)
    try:
        remote = ray.remote(num_cpus=1)(_episode)
        # a model travels with its task: a cluster's workers need not see the driver's disk
        tasks = [replace(t, policy=t.policy.shipped()) for t in tasks]
        refs = [remote.remote(t) for t in tasks]
        index = {r: k for k, r in enumerate(refs)}
        out: list[dict[str, Any] | None] = [None] * len(refs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for r in done:
                try:
                    out[index[r]] = ray.get(r)
                except ray.exceptions.RayTaskError as exc:  # a user error in a worker: one line
                    if isinstance(exc.cause, RobodrawError):
                        raise exc.cause from None
                    raise
                if progress:
                    progress(1)
        return [r for r in out if r is not None]
    finally:
        if started:
            ray.shutdown()
