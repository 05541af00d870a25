"""The package map of ``docs/architecture.md``, enforced by reading every module's imports.

Each rule names a package and the modules it must never import (a prefix matches the module
and everything under it). Imports inside functions count too: a lazy import is still a
dependency. The test reads the source with :mod:`ast`; it imports nothing of the project.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robodraw_core", "configs", "planners", "robodraw_env", "agents", "hardware", "robodraw")
PROJECT = (*PACKAGES, "benchmarks", "tests")
LEARNING = ("gymnasium", "torch", "stable_baselines3", "sb3_contrib", "tensorboard")
POLICIES = ("agents.policy", "agents.rule", "agents.proportional", "agents.obs", "agents.learned")
ENV_TASK = ("robodraw_env.env", "robodraw_env.episode", "robodraw_env.task",
            "robodraw_env.observation")


@dataclass(frozen=True)
class Rule:
    """Modules under ``package`` never import ``never`` (prefixes), except ``allowed``."""

    package: str
    never: tuple[str, ...]
    allowed: tuple[str, ...] = field(default=())
    why: str = ""


RULES = (
    Rule("robodraw_core", (*(m for m in PROJECT if m != "robodraw_core"), *LEARNING, "pymunk"),
         why="the foundation is below every stage"),
    Rule("configs", PROJECT, why="settings are data; the code that reads them is above"),
    Rule("planners", ("robodraw_env", "agents", "hardware", "robodraw", "benchmarks", *LEARNING,
                      "pymunk"),
         why="planning knows nothing of the env, the policies, the robot or learning"),
    Rule("robodraw_env.vision", ("robodraw_env", "agents", "hardware", "robodraw", *LEARNING,
                                 "pymunk"),
         allowed=("robodraw_env.vision",),
         why="vision must work on real photos: it knows nothing of the sim or the env"),
    Rule("robodraw_env.sim", (*ENV_TASK, "agents", "hardware", "robodraw", *LEARNING),
         why="the sim is one executor behind the env's protocol, not a part of the task"),
    Rule("robodraw_env", ("agents", "hardware", "robodraw", "torch", "stable_baselines3",
                          "sb3_contrib"),
         why="the env takes any executor and any policy; the robot and the agents sit above"),
    *(Rule(m, ("robodraw_env.sim", "robodraw_env.env"),
           why="the task, its state and its observation are the same for every executor")
      for m in ("robodraw_env.episode", "robodraw_env.task", "robodraw_env.observation")),
    Rule("agents", ("hardware", "robodraw"), why="policies run on any executor"),
    Rule("agents.policy", ("agents.evaluation", "agents.run_log", "agents.reports", "torch",
                           "stable_baselines3"),
         why="the protocol and make_policy load a saved model only through agents.learned"),
    Rule("agents.rule", ("agents.evaluation", "agents.run_log", "agents.reports", "agents.learned",
                         *LEARNING), why="a hand-made policy needs no learning stack"),
    Rule("agents.proportional", ("agents.evaluation", "agents.run_log", "agents.reports",
                                 "agents.learned", *LEARNING),
         why="a hand-made policy needs no learning stack"),
    Rule("agents.learned", ("agents.evaluation", "agents.run_log", "agents.reports"),
         why="training does not depend on how it is evaluated or reported"),
    Rule("agents.evaluation", ("agents.reports",),
         why="evaluation writes records; reports read them back"),
    Rule("agents.run_log", ("agents.reports", "agents.evaluation"),
         why="a run's record format stands alone; reports read it"),
    Rule("agents.reports", ("robodraw_env", "hardware", "robodraw", *LEARNING, *POLICIES,
                            "agents.evaluation", "agents.run_log"),
         allowed=("agents.evaluation.stats", "agents.run_log.record"),
         why="reports read JSON and run directories: record formats only"),
    Rule("hardware", ("agents", "robodraw"), why="the robot is an executor; policies sit above"),
)


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path, root: Path = ROOT) -> set[str]:
    """Every module ``path`` imports, at module level or inside functions."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    pkg = module_name(path, root).split(".")
    if path.name != "__init__.py":
        pkg = pkg[:-1]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg[: len(pkg) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            out.add(base)
            # ``from package import module`` imports the module too
            out.update(f"{base}.{a.name}" for a in node.names)
    return out


def under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def project_modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            mods[module_name(p)] = p
    return mods


def violations(mods: dict[str, Path], root: Path = ROOT) -> list[str]:
    found = []
    for name, path in mods.items():
        targets = imports(path, root)
        for rule in RULES:
            if not under(name, rule.package):
                continue
            for t in sorted(targets):
                if any(under(t, a) for a in rule.allowed):
                    continue
                bad = [n for n in rule.never if under(t, n)]
                if bad:
                    found.append(f"{name} imports {t} ({rule.package} never imports {bad[0]}: "
                                 f"{rule.why})")
    return found


def test_every_package_keeps_its_never_rules() -> None:
    found = violations(project_modules())
    assert not found, "\n".join(found)


def _resolve(target: str, mods: dict[str, Path]) -> str | None:
    """The project module an import names (``from pkg import name`` may name a symbol)."""
    while target and target not in mods:
        target = target.rpartition(".")[0]
    return target or None


def cycles(mods: dict[str, Path], root: Path = ROOT) -> list[list[str]]:
    """Import cycles between project modules (Tarjan's strongly connected components).

    A package's ``__init__`` importing its own submodules is not a cycle: it is how a package
    exports its names, so edges from a package to modules under it are left out.
    """
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        edges = set()
        for t in imports(path, root):
            r = _resolve(t, mods)
            if r and r != name and not under(r, name):
                edges.add(r)
        graph[name] = edges
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles() -> None:
    found = cycles(project_modules())
    assert not found, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("source, expected", [
    ("from robodraw_env.env import RoboDrawEnv\n", "robodraw_env.env"),
    ("def f():\n    import agents.rule\n", "agents.rule"),
    ("from robodraw_env import sim\n", "robodraw_env.sim"),
    ("from ..robodraw_env import env\n", "robodraw_env.env"),
])
def test_the_reader_sees_every_kind_of_import(tmp_path: Path, source: str, expected: str) -> None:
    """The checker itself: module-level, lazy, ``from package import module`` and relative
    imports are all found, and the planted violation is reported."""
    (tmp_path / "planners" / "sub").mkdir(parents=True)
    bad = tmp_path / "planners" / "sub" / "bad.py"
    bad.write_text(source.replace("..robodraw_env", "...robodraw_env"))
    assert expected in imports(bad, tmp_path)
    found = violations({"planners.sub.bad": bad}, tmp_path)
    assert found and all("(planners never imports" in f for f in found), found


def test_a_planted_cycle_is_found(tmp_path: Path) -> None:
    (tmp_path / "planners").mkdir()
    a, b = tmp_path / "planners" / "a.py", tmp_path / "planners" / "b.py"
    a.write_text("import planners.b\n")
    b.write_text("def f():\n    from planners import a\n")
    mods = {"planners.a": a, "planners.b": b}
    assert cycles(mods, tmp_path) == [["planners.a", "planners.b"]]
    b.write_text("import numpy\n")
    assert cycles(mods, tmp_path) == []


def test_the_map_names_every_module() -> None:
    """``docs/architecture.md`` names every module (the commands excepted: one per command),
    so a new module is placed on the map, with its package's rules, when it is added."""
    import re

    doc = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    doc = re.sub(r"```.*?```", "", doc, flags=re.S)  # the diagram is not the map
    named: set[str] = set()
    for span in re.findall(r"`([^`]+)`", doc):
        named.update(re.split(r"[\s/,()]+", span))
    missing = [name for name, path in project_modules().items()
               if not path.name.startswith("__") and ".commands." not in name
               and path.stem not in named]
    assert not missing, f"not on docs/architecture.md: {missing}"
