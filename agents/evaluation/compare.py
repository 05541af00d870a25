"""Several policies on the same seeded drawings and brushes: the correction benchmark's runner.

Every policy plays episode k with seed ``seed + k`` on the same drawing (file k mod n of a
directory, or the env corpus's draw from that seed), so the per-episode executor parameters
(brush, paper) are the same for every policy too: differences are the policies'. One
(policy, seed) episode is one :class:`EpisodeTask`, run in-process or fanned out over Ray
(:mod:`agents.evaluation.fanout`) with the same records either way; :func:`compare_document` assembles
the ``robodraw.compare/1`` JSON that ``robodraw report`` renders (see
:mod:`agents.reports.compare_page`).
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from agents.evaluation.stats import quality_curve
from planners.types import Drawing
from robodraw_core.errors import ConfigError, InputError

FORMAT = "robodraw.compare/1"
BUILTIN_POLICIES = ("rule", "proportional", "rule-tuned", "proportional-tuned", "ilc")
#: fields that differ between two runs of the same comparison (everything else is identical)
TIMING_KEYS = ("wall_s", "run")


@dataclass(frozen=True)
class PolicySpec:
    """A policy to compare: its display name and how to build it (``rule``, … or a model)."""

    name: str
    source: str
    #: a model's files as bytes (name → content), for workers that cannot see the path
    blobs: tuple[tuple[str, bytes], ...] = ()
    #: the env's keyword arguments for this entry (None: the comparison's common ones)
    env_kwargs: dict[str, Any] | None = None

    def shipped(self) -> PolicySpec:
        """This spec with the model's files inside it (for a cluster without shared disk)."""
        if self.source in BUILTIN_POLICIES or self.blobs:
            return self
        p = Path(self.source)
        files = [p] + [q for q in (p.with_suffix(".json"),) if q.is_file()]
        return replace(self, blobs=tuple((q.name, q.read_bytes()) for q in files))


def _show(x: Any) -> str:
    return x if isinstance(x, str) else json.dumps(x, sort_keys=True)


def with_env_variants(policies: Sequence[PolicySpec], variants: Sequence[dict[str, Any]]
                      ) -> list[PolicySpec]:
    """Every policy under every env keyword set (several ``--env-kwargs``), variant-major.

    With one set the names stay as they are; with several each name gets the
    settings that tell the sets apart, e.g. ``rule [z_start=calibrated]``.
    """
    if len(variants) <= 1:
        return [replace(p, env_kwargs=dict(variants[0]) if variants else {}) for p in policies]
    keys = sorted({k for v in variants for k in v})
    differ = [k for k in keys if len({json.dumps(v.get(k), sort_keys=True) for v in variants}) > 1]
    out = []
    for i, v in enumerate(variants):
        label = ", ".join(f"{k}={_show(v[k]) if k in v else 'default'}" for k in differ) or f"#{i + 1}"
        out += [replace(p, name=f"{p.name} [{label}]", env_kwargs=dict(v)) for p in policies]
    return out


@dataclass(frozen=True)
class EpisodeTask:
    """One (policy, seed) episode: everything a worker needs, nothing it must look up."""

    policy: PolicySpec
    env_id: str
    env_kwargs: dict[str, Any]
    seed: int
    index: int
    drawing: Drawing | None = None
    drawing_name: str | None = None
    keep_image: bool = True


def parse_policies(text: str) -> list[PolicySpec]:
    """``"rule,proportional,ppo=runs/a/model.zip"`` → specs (``NAME=`` is optional).

    A model's default name is its file stem, or its folder's name for a generic stem
    (``model``, ``best_model``); repeated names get ``-2``, ``-3``.
    """
    specs: list[PolicySpec] = []
    items = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not t for t in items):
        raise ConfigError(f"--policies: expected a comma-separated list such as "
                          f"'rule,proportional,PATH.zip', got {text!r}")
    for item in items:
        name, eq, src = item.partition("=")
        if not eq:
            name, src = "", item
        name, src = name.strip(), src.strip()
        if src not in BUILTIN_POLICIES:
            p = Path(src)
            if not (src.endswith(".zip") or p.is_file()):
                raise ConfigError(f"--policies: unknown policy {src!r}: expected one of "
                                  f"{', '.join(BUILTIN_POLICIES)} or a path to a "
                                  "Stable-Baselines3 model .zip or a residual model .json")
            if not p.is_file():
                raise InputError(f"--policies: {p}: policy file not found")
            if not name:
                name = p.parent.name if p.stem in ("model", "best_model", "final_model") and p.parent.name else p.stem
        name = name or src
        base, k = name, 2
        while any(s.name == name for s in specs):
            name, k = f"{base}-{k}", k + 1
        specs.append(PolicySpec(name, src))
    return specs


def parse_env_kwargs(text: str | None) -> dict[str, Any]:
    """``--env-kwargs`` JSON → a dict for ``gymnasium.make`` (an object, or an error)."""
    if not text:
        return {}
    try:
        out = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"--env-kwargs: malformed JSON ({exc}); expected an object such as "
                          f"'{{\"z_start\": \"calibrated\"}}'") from None
    if not isinstance(out, dict):
        raise ConfigError(f"--env-kwargs: expected a JSON object, got {type(out).__name__}")
    return out


def make_env(env_id: str, env_kwargs: dict[str, Any], label: str | None = None) -> Any:
    """``gymnasium.make(env_id, render_mode="rgb_array", **env_kwargs)``, errors worded for the
    CLI (prefixed by ``label``, default: the ``--env-kwargs`` given)."""
    import gymnasium as gym

    import robodraw_env
    from robodraw_core.errors import RobodrawError

    if env_id not in robodraw_env.ENV_IDS:
        raise ConfigError(f"--env-id: expected one of {list(robodraw_env.ENV_IDS)}, got {env_id!r}")
    label = label or f"--env-kwargs {json.dumps(env_kwargs)}"
    try:
        return gym.make(env_id, render_mode="rgb_array", **env_kwargs)
    except RobodrawError as exc:
        if not env_kwargs:
            raise
        raise ConfigError(f"{label}: {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"{label}: {exc}") from None


def load_drawings(spec: str | None, env: Any, env_kwargs: dict[str, Any]
                  ) -> tuple[list[tuple[str, Drawing]] | None, dict[str, Any]]:
    """``--drawings``: a directory / image → named drawings; else a corpus spec for the env.

    A corpus spec (``synthetic``, ``kanji``, ``bundled``, or what the env's ``corpus`` accepts)
    goes into the env's keyword arguments; the env then draws one drawing per seed.
    """
    if not spec:
        return None, env_kwargs
    p = Path(spec)
    if not p.exists():
        if "corpus" in env_kwargs and env_kwargs["corpus"] != spec:
            raise ConfigError(f"--drawings {spec!r} and --env-kwargs corpus {env_kwargs['corpus']!r} "
                              "disagree; give one")
        return None, {**env_kwargs, "corpus": spec}
    from robodraw_env.corpus import FileCorpus, load_image_drawing, resize_drawing

    files = FileCorpus(p).files
    size = int(env.unwrapped.config.canvas_px)
    out = []
    for f in files:
        d = load_image_drawing(f)
        # as the env's own file corpus does: the default canvas takes images as they are
        if size != 580 and d.shape != (size, size):
            d = resize_drawing(d, size)
        out.append((f.stem, d))
    return out, env_kwargs


def build_tasks(policies: Sequence[PolicySpec], env_id: str, env_kwargs: dict[str, Any],
                episodes: int, seed: int, drawings: Sequence[tuple[str, Drawing]] | None,
                keep_image: bool = True) -> list[EpisodeTask]:
    """Policy-major tasks: every policy gets seeds ``seed … seed+episodes-1`` and the same drawings."""
    tasks = []
    for spec in policies:
        for k in range(episodes):
            name, d = drawings[k % len(drawings)] if drawings else (None, None)
            kw = dict(env_kwargs if spec.env_kwargs is None else spec.env_kwargs)
            tasks.append(EpisodeTask(spec, env_id, kw, seed + k, k, d, name, keep_image))
    return tasks


@dataclass
class WorkerCache:
    """Envs and policies a process has built, reused across its tasks (building is slow)."""

    envs: dict[str, Any] = field(default_factory=dict)
    policies: dict[tuple[str, str], Any] = field(default_factory=dict)
    model_dir: Path | None = None

    def env(self, env_id: str, env_kwargs: dict[str, Any]) -> tuple[str, Any]:
        key = json.dumps([env_id, env_kwargs], sort_keys=True)
        if key not in self.envs:
            self.envs[key] = make_env(env_id, env_kwargs)
        return key, self.envs[key]

    def policy(self, spec: PolicySpec, env_key: str, env: Any) -> Any:
        from agents.policy import make_policy

        key = (env_key, f"{spec.name}={spec.source}")
        if key not in self.policies:
            self.policies[key] = make_policy(self._materialise(spec), env)
        return self.policies[key]

    def _materialise(self, spec: PolicySpec) -> str:
        """A path this process can load: the source itself, or the shipped bytes on local disk."""
        if not spec.blobs or Path(spec.source).is_file():
            return spec.source
        import tempfile

        if self.model_dir is None:
            self.model_dir = Path(tempfile.mkdtemp(prefix="robodraw-models-"))
        digest = hashlib.sha1(b"".join(b for _, b in spec.blobs)).hexdigest()[:16]
        d = self.model_dir / digest
        d.mkdir(exist_ok=True)
        for name, data in spec.blobs:
            (d / name).write_bytes(data)
        return str(d / spec.blobs[0][0])

    def close(self) -> None:
        for env in self.envs.values():
            env.close()
        self.envs.clear()
        self.policies.clear()


_PROCESS_CACHE = WorkerCache()


def drawing_source(env: Any) -> str:
    """Where the episode's drawing came from (``synthetic``, ``kanjivg:永``, a file path)."""
    try:
        d = env.unwrapped.episode.drawing
    except RuntimeError:  # no episode yet
        return ""
    return str(getattr(d, "source", "") or "")


def run_task(task: EpisodeTask, cache: WorkerCache | None = None) -> dict[str, Any]:
    """One episode → its record (``runner.run_episode``'s, plus drawing and policy), and
    the final overlap picture as PNG bytes under ``_png`` (the caller saves it)."""
    from agents.evaluation.runner import run_episode

    cache = cache if cache is not None else _PROCESS_CACHE
    env_key, env = cache.env(task.env_id, task.env_kwargs)
    policy = cache.policy(task.policy, env_key, env)
    t0 = time.perf_counter()
    row = run_episode(env, policy, task.seed, task.drawing)
    row["wall_s"] = round(time.perf_counter() - t0, 4)
    src = drawing_source(env)
    if task.drawing_name is not None:
        name = task.drawing_name
    elif src and src not in ("synthetic", "array"):
        name = Path(src).stem if ("/" in src or src.endswith(".png")) else src
    else:  # a generated drawing is named by the seed that made it
        name = f"{src or 'drawing'} seed {task.seed}"
    row = {"policy": task.policy.name, "index": task.index, "drawing": name,
           "drawing_source": src} | row
    if task.keep_image:
        import cv2

        pic = env.unwrapped.overlap_picture()
        ok, buf = cv2.imencode(".png", cv2.cvtColor(pic, cv2.COLOR_RGB2BGR))
        if ok:
            row["_png"] = buf.tobytes()
    return row


def run_local(tasks: Sequence[EpisodeTask], progress: Callable[[int], None] | None = None
              ) -> list[dict[str, Any]]:
    """Every task in this process, in order (one env per configuration, reused)."""
    cache = WorkerCache()
    out = []
    try:
        for t in tasks:
            out.append(run_task(t, cache))
            if progress:
                progress(1)
    finally:
        cache.close()
    return out


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "policy"


def _figure(summary: dict[str, Any], name: str) -> dict[str, Any]:
    ci = summary["ci"].get(name)
    out: dict[str, Any] = {"value": summary[name], "ci": ci}
    if ci is not None:
        out |= {"ci_low": ci[0], "ci_high": ci[1]}
    return out


def compare_document(policies: Sequence[PolicySpec], rows: Sequence[dict[str, Any]],
                     out_dir: Path | None, meta: dict[str, Any]) -> dict[str, Any]:
    """The ``robodraw.compare/1`` JSON for ``rows`` (in task order); saves final images under
    ``out_dir/images`` (paths in the JSON are relative to ``out_dir``)."""
    from agents.evaluation.stats import (
        CI_LEVEL,
        CI_RESAMPLES,
        CI_SEED,
        SUMMARY_FIGURES,
        summarize,
    )

    pols = []
    for k, spec in enumerate(policies):
        eps = []
        for r in (r for r in rows if r["policy"] == spec.name):
            r = dict(r)
            png = r.pop("_png", None)
            if png is not None and out_dir is not None:
                rel = Path("images") / f"{k + 1:02d}-{_safe(spec.name)}-{r['seed']}.png"
                (out_dir / rel).parent.mkdir(parents=True, exist_ok=True)
                (out_dir / rel).write_bytes(png)
                r["final_image"] = rel.as_posix()
            eps.append(r)
        s = summarize(eps, spec.name)
        summary = {name: _figure(s, name) for name in SUMMARY_FIGURES if s[name] is not None}
        pols.append({
            "name": spec.name,
            "source": spec.source,
            **({"env_kwargs": spec.env_kwargs} if spec.env_kwargs is not None else {}),
            "summary": summary,
            "reasons": s["reasons"],
            **({"episodes_with_unfixable": s["episodes_with_unfixable"]}
               if "episodes_with_unfixable" in s else {}),
            "episodes": eps,
        })
    return {
        "format": FORMAT,
        "ci": {"level": CI_LEVEL, "method": "bootstrap", "success_rate": "wilson",
               "resamples": CI_RESAMPLES, "seed": CI_SEED},
        **meta,
        "policies": pols,
    }


def strip_timing(doc: Any) -> Any:
    """``doc`` without :data:`TIMING_KEYS` at any depth: what two runs must agree on."""
    if isinstance(doc, dict):
        return {k: strip_timing(v) for k, v in doc.items() if k not in TIMING_KEYS}
    if isinstance(doc, list):
        return [strip_timing(v) for v in doc]
    return doc


TABLE_COLUMNS: tuple[tuple[str, str, int], ...] = (
    ("success_rate", "success", 2),
    ("median_iterations", "median exec", 1),
    ("mean_final_f1", "F1", 3),
    ("mean_final_f1_tolerant", "F1 0.3 mm", 3),
    ("mean_final_iou", "IoU", 3),
    ("mean_junction_fraction", "junctions", 2),
    ("mean_end_fraction", "ends", 2),
    ("mean_ink_outside", "ink outside", 3),
    ("mean_end_reached_fraction", "ends reached", 2),
    ("mean_end_over_mm", "overshoot mm", 2),
    ("mean_width_error", "width err", 3),
    ("mean_centreline_mean_mm", "centreline mm", 3),
    ("mean_centreline_p95_mm", "worst p95 mm", 2),
)


def text_table(doc: dict[str, Any]) -> str:
    """Policies × figures, each ``value [low, high]`` (95 % CI), for the terminal."""
    head = ["policy", "episodes", *(label for _, label, _ in TABLE_COLUMNS)]
    lines = []
    for p in doc["policies"]:
        cells = [p["name"], str(len(p["episodes"]))]
        for key, _, d in TABLE_COLUMNS:
            f = p["summary"].get(key)
            if f is None or f["value"] is None:
                cells.append("—")
                continue
            ci = f" [{f['ci'][0]:.{d}f}, {f['ci'][1]:.{d}f}]" if f.get("ci") else ""
            cells.append(f"{f['value']:.{d}f}{ci}")
        lines.append(cells)
    widths = [max(len(r[i]) for r in [head, *lines]) for i in range(len(head))]
    fmt = "  ".join(f"{{:{'<' if i == 0 else '>'}{w}}}" for i, w in enumerate(widths))
    return "\n".join([fmt.format(*head), *(fmt.format(*r) for r in lines),
                      "[low, high]: 95 % CI (success: Wilson; others: bootstrap over episodes); "
                      "median exec: over accepted episodes"])


def plot(doc: dict[str, Any], path: Path) -> Path:
    """``compare.png``: F1 and connected-junction fraction vs executions, one line per policy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=100)
    for ax, (key, label) in zip(axes, (("f1", "F1"), ("junction_fraction", "junctions connected (fraction)"))):
        for k, p in enumerate(doc["policies"]):
            curve = quality_curve(p["episodes"], key)
            if curve is None:  # no per-iteration record
                continue
            xs, mean, lo, hi = curve
            colour = f"C{k % 10}"
            med = p["summary"].get("median_iterations", {}).get("value")
            ax.plot(xs, mean, "-o", ms=3, color=colour,
                    label=p["name"] + (f" (median {med:g} to accept)" if med is not None else ""))
            ax.fill_between(xs, lo, hi, color=colour, alpha=0.18, lw=0)
        ax.set_xlabel("executions")
        ax.set_ylabel(label)
        ax.set_ylim(0.0, 1.02)
        ax.grid(alpha=0.3)
        ax.set_title(f"{label} (mean, 95 % CI)", fontsize=10)
    axes[0].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{doc.get('env_id', '')}: {doc.get('episodes', '')} episodes per policy, "
                 f"seed {doc.get('seed', '')}; a stopped episode keeps its last value", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
