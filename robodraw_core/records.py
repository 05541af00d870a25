"""Figure records: a measured figure with what it is (statistic, n, unit, split), and the run's
provenance (command, commit, machine, a CPU reference measured in the same run).

Every figure the README quotes lives in such a record under ``docs/figures/``; ``robodraw
figures`` renders the README's tables from them. Timings carry across machines only as
ratios, so a record's timings come with ``per_reference``: the time over the time of a fixed
CPU workload (:func:`reference_ms`, a mix of interpreter-bound Python and vectorised numpy,
like the project's own code) measured before and after the run; rates are multiplied by it.
"""

from __future__ import annotations

import contextlib
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import numpy as np

SCHEMA = "robodraw.record/1"
#: Units a figure may have; the first group are times, the second rates (per second).
TIME_UNITS = {"ms": 1.0, "s": 1000.0}
RATE_UNITS = ("steps/s", "lines/s")
UNITS = (*TIME_UNITS, *RATE_UNITS, "px", "mm", "", "x")
STATISTICS = ("median", "mean", "worst", "best", "paired mean", "fraction", "count", "ratio",
              "value", "rate")


@dataclass(frozen=True)
class FigureSpec:
    """What a figure is: ``statistic`` over ``n`` ``n_of`` (``n`` an int, or the name of
    another figure of the same run holding the count or a list to count, (full, quick) for a
    count that ``--quick`` changes, or a function of the key and the run's figures), in ``unit``;
    ``split`` the data it was measured on; ``note`` anything a reader needs to read it
    (a best-of-k timing, a paired difference, what the ratio is against)."""

    statistic: str
    n_of: str = ""
    n: int | str | tuple[int, int] | Callable[[str, dict[str, Any]], int | None] | None = None
    unit: str = ""
    split: str | None = None
    note: str = ""

    def __post_init__(self) -> None:
        if self.statistic not in STATISTICS:
            raise ValueError(f"statistic {self.statistic!r}: expected one of {STATISTICS}")
        if self.unit not in UNITS:
            raise ValueError(f"unit {self.unit!r}: expected one of {UNITS}")

    @property
    def timing(self) -> bool:
        return self.unit in TIME_UNITS or self.unit in RATE_UNITS

    def count(self, key: str, figures: dict[str, Any], quick: bool = False) -> int | None:
        """``n`` resolved against the run's other figures."""
        if self.n is None or isinstance(self.n, int):
            return self.n
        if isinstance(self.n, tuple):
            return self.n[1] if quick else self.n[0]
        if callable(self.n):
            return self.n(key, figures)
        v = figures.get(self.n)
        if isinstance(v, (list, tuple, dict)):
            return len(v)
        return None if v is None else int(v)


@dataclass(frozen=True)
class Described:
    """Figure specs by key pattern (``fnmatch``), first match wins; a suite's ``FIGURES``."""

    patterns: tuple[tuple[str, FigureSpec], ...]
    info: tuple[str, ...] = field(default_factory=tuple)  # keys that are settings, not figures

    def spec(self, key: str) -> FigureSpec | None:
        for pat, spec in self.patterns:
            if fnmatchcase(key, pat):
                return spec
        return None


def describe(figures: dict[str, Any], described: Described, reference: float | None,
             where: str, quick: bool = False) -> dict[str, dict[str, Any]]:
    """Every figure with its spec; a key no pattern names is an error (a figure nobody can read)."""
    out: dict[str, dict[str, Any]] = {}
    missing = []
    for key, value in figures.items():
        if any(fnmatchcase(key, p) for p in described.info):
            out[key] = {"value": value, "statistic": "value", "info": True}
            continue
        spec = described.spec(key)
        if spec is None:
            missing.append(key)
            continue
        row: dict[str, Any] = {"value": value, "statistic": spec.statistic,
                               "n": spec.count(key, figures, quick), "n_of": spec.n_of, "unit": spec.unit}
        if spec.split:
            row["split"] = spec.split
        if spec.note:
            row["note"] = spec.note
        if spec.timing and reference and isinstance(value, (int, float)):
            row["per_reference"] = per_reference(float(value), spec.unit, reference)
        out[key] = row
    if missing:
        raise ValueError(f"{where}: figures without a description (statistic, n, unit): "
                         + ", ".join(missing))
    return out


def per_reference(value: float, unit: str, reference_ms: float) -> float:
    """A time over the reference workload's time; a rate times it (per reference workload)."""
    if unit in TIME_UNITS:
        return round(value * TIME_UNITS[unit] / reference_ms, 4)
    return round(value * reference_ms / 1000.0, 4)


def _python_part(n: int) -> int:
    acc = 0
    d: dict[int, int] = {}
    for i in range(n):
        acc = (acc + i * i) % 1_000_003
        d[i & 255] = acc
    return acc + len(d)


def _numpy_part(rng: np.random.Generator, reps: int) -> float:
    a = rng.standard_normal((384, 384))
    s = 0.0
    for _ in range(reps):
        b = np.sort(a, axis=1)
        c = np.hypot(b, a.T) > 1.0
        s += float(np.count_nonzero(c)) + float(np.cumsum(a[:, :8], axis=0)[-1, 0])
        small = a[:16, :2]
        for _k in range(50):  # small-array calls: the per-call overhead the sim pays
            small = small * 0.999 + 0.001
    return s


def reference_ms(repeats: int = 5) -> dict[str, float]:
    """The fixed CPU workload's time (median of ``repeats``), its Python and numpy parts and
    their spread (max/min − 1 over the repeats), single-threaded as the figures are."""
    rng = np.random.default_rng(0)
    py, nu = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _python_part(200_000)
        py.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        _numpy_part(rng, 20)
        nu.append(time.perf_counter() - t0)
    tot = np.add(py, nu)
    return {"reference_ms": round(float(np.median(tot)) * 1e3, 2),
            "python_ms": round(float(np.median(py)) * 1e3, 2),
            "numpy_ms": round(float(np.median(nu)) * 1e3, 2),
            "spread": round(float(tot.max() / tot.min() - 1.0), 3), "repeats": repeats}


def cpu_model() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """Cores, CPU model, load average now, Python and numpy versions."""
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return {"cores": os.cpu_count(), "cpu": cpu_model(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__,
            "load_average_at_start": None if load is None else round(load, 2)}


def commit(where: Path | None = None) -> tuple[str | None, bool]:
    """The git commit of the checkout (None outside one) and whether its code has local
    changes (``docs/`` aside)."""
    cwd = where or Path(__file__).resolve().parent
    sha, dirty = None, False
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        sha = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=5, cwd=cwd, check=False).stdout.strip() or None
        if sha:
            # records and pictures under docs/ are what runs write, not what they ran
            st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                 ":(top)", ":(top,exclude)docs"],
                                capture_output=True, text=True, timeout=5, cwd=cwd, check=False)
            dirty = bool(st.stdout.strip())
    return sha, dirty


_COMMAND: list[str] | None = None


def set_command(argv: list[str]) -> None:
    """The command records of this process name (``robodraw.cli.main`` sets it)."""
    global _COMMAND
    _COMMAND = list(argv)


def command_line() -> str:
    """The command as a user would type it: the one :func:`set_command` gave, else this
    process's (``python script.py …`` for a script)."""
    if _COMMAND is not None:
        return shlex.join(_COMMAND)
    argv = list(sys.argv)
    if argv and Path(argv[0]).name in ("robodraw", "__main__.py"):
        argv[0] = "robodraw"
    elif argv and argv[0].endswith(".py"):
        argv = ["python", os.path.relpath(argv[0]) if os.path.isabs(argv[0]) else argv[0], *argv[1:]]
    return shlex.join(argv)


def provenance(command: str | None = None) -> dict[str, Any]:
    """How to redo a run: its command, commit, date and machine."""
    sha, dirty = commit()
    return {"command": command or command_line(), "commit": sha, "dirty": dirty,
            "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "machine": machine()}
