"""YAML defaults shipped with robodraw; :func:`config_path` finds one by name."""

from __future__ import annotations

from pathlib import Path

CONFIG_DIR = Path(__file__).resolve().parent


def config_path(name: str) -> Path:
    """Path of a bundled config, e.g. ``config_path("env")`` → ``configs/env.yaml``."""
    p = CONFIG_DIR / (name if name.endswith(".yaml") else f"{name}.yaml")
    if not p.is_file():
        known = sorted(x.stem for x in CONFIG_DIR.glob("*.yaml"))
        raise FileNotFoundError(f"no bundled config {name!r}; known: {known}")
    return p
