"""The common policy protocol, and :func:`make_policy`: rule, proportional and learned policies
are interchangeable."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from robodraw_core.errors import InputError


@runtime_checkable
class Policy(Protocol):
    """Maps an env observation to an action in the env's ``Box(-1, 1)`` action space.

    A policy with memory across executions (the proportional corrector's secant, ILC's
    brush factor) also has ``get_state() -> dict`` (JSON-ready) and ``set_state(dict)``: run
    logs save it with every execution and a resumed run restores it
    (:mod:`agents.run_log.loop`)."""

    def reset(self) -> None:
        """Forget per-episode memory (call at every env reset)."""

    def predict(self, obs: dict[str, np.ndarray], deterministic: bool = True) -> np.ndarray:
        """The action for ``obs``."""


def make_policy(spec: str, env: Any, twin: bool = True) -> Policy:
    """``"rule"``, ``"proportional"`` (``-tuned``: the validation split's settings), ``"ilc"``
    (iterative learning control, :mod:`agents.ilc`) or a path to a saved SB3 model, for ``env``.

    An env that pre-compensates on the brush twin (``precompensate > 0``) is also given a
    second instance of the same corrector to rehearse with (its memory is the twin's, not
    the real loop's), unless ``twin=False``."""
    policy = _make(spec, env)
    base = getattr(env, "unwrapped", env)
    if (twin and getattr(getattr(base, "config", None), "precompensate", 0) > 0
            and hasattr(base, "set_twin")):
        base.set_twin(_make(spec, env))
    return policy


def _make(spec: str, env: Any) -> Policy:
    from agents.ilc import ILCPolicy
    from agents.proportional import ProportionalPolicy
    from agents.rule import RulePolicy

    if spec == "ilc":
        return ILCPolicy.for_env(env)
    if spec == "rule":
        return RulePolicy.for_env(env)
    if spec == "proportional":
        return ProportionalPolicy.for_env(env)
    if spec in ("rule-tuned", "proportional-tuned"):
        kw = tuned_settings(spec.split("-")[0], getattr(env.unwrapped.config, "z_start", "fixed"))
        cls = RulePolicy if spec.startswith("rule") else ProportionalPolicy
        return cls.for_env(env, **kw)
    if spec.endswith(".json"):  # a residual on ILC (agents.learned.residual)
        from agents.learned.residual import ResidualILCPolicy

        return ResidualILCPolicy.load(spec, env)
    if spec.endswith(".zip") or Path(spec).exists():
        from agents.learned.sb3_policy import SB3Policy

        pol = SB3Policy(spec)
        pol.check_spaces(env)
        return pol
    raise InputError(f"--policy: expected 'rule', 'proportional', 'rule-tuned', "
                     f"'proportional-tuned', 'ilc', a model .zip or a residual model .json, "
                     f"got {spec!r}")


def tuned_settings(name: str, z_start: str) -> dict[str, Any]:
    """The corrector's settings chosen on the validation split (``configs/correctors.yaml``,
    written by ``benchmarks/tune_correctors.py``) for this preliminary depth."""
    from configs import CONFIG_DIR
    from robodraw_core.configio import load_yaml

    path = CONFIG_DIR / "correctors.yaml"
    if not path.is_file():
        raise InputError(f"{path}: no tuned settings (run benchmarks/tune_correctors.py)")
    data = load_yaml(path)
    try:
        row = dict(data[name][z_start])
    except (KeyError, TypeError):
        raise InputError(f"{path}: no settings for {name!r} with z_start {z_start!r}") from None
    return {k: v for k, v in row.items() if not k.startswith("val_")}
