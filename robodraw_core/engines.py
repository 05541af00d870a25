"""Choosing between a compiled kernel and the Python code it reproduces (the tuft's pymunk
space, the order search): one rule for every such pair, so a user switches them alike."""

from __future__ import annotations

import os


def pick_engine(engine: str, env_var: str, reference: str, what: str) -> str:
    """``"compiled"`` or ``reference`` for a requested ``engine``: ``"auto"`` reads ``env_var``
    and then means compiled where numba imports (the reference otherwise); anything else must
    be one of the two names."""
    if engine == "auto":
        engine = os.environ.get(env_var, "auto")
    if engine == "auto":
        try:
            import numba  # noqa: F401
        except ImportError:
            return reference
        return "compiled"
    if engine not in ("compiled", reference):
        raise ValueError(f"{what}: expected 'auto', 'compiled' or '{reference}', got {engine!r}")
    return engine
