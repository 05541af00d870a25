"""``robodraw report COMPARE.json``: policies side by side, with confidence intervals.

Accepted input (JSON). The general form, ``robodraw.compare/1``::

    {
      "format": "robodraw.compare/1",            # optional
      "ci": {"level": 0.95, "method": "bootstrap"},  # optional: how the given CIs were made
      "policies": [
        {
          "name": "rule",                          # required (or "policy")
          "source": "runs/train/model.zip",        # optional: the policy argument
          "training_log": "runs/train/tb",         # optional: TensorBoard log dir of its training
          "summary": {                             # optional; any metric, either form:
            "success_rate": {"value": 0.8, "ci": [0.6, 0.95]},   # or "ci_low" / "ci_high"
            "mean_final_iou": 0.71                 # a bare number: the report adds a CI
          },
          "episodes": [                            # required (or "per_episode")
            {
              "drawing": "pavilion",               # optional (default: "seed N"): grid row
              "seed": 3,
              "iterations": 5, "terminated": true, "reason": "accepted",
              "final_iou": 0.74, "final_f1": 0.85, # any numeric final figures
              "per_iteration": [                   # optional: the quality-vs-executions plot
                {"executions": 1, "iou": 0.31, "f1": 0.47, "junctions_connected": 10,
                 "junctions_total": 17}, ...],
              "final_image": "imgs/rule-3.png",    # optional: the last overlap picture, or
              "run_dir": "runs/rule-3"             #   a run directory (its last overlap.png)
            }, ...]
        }, ...]
    }

Relative paths are relative to the JSON file. Also accepted: the output of
``robodraw evaluate --json`` (one policy: ``policy``, ``per_episode`` and its flat summary
figures), or a list of such outputs. Summary figures given without a CI get a 95 % CI
computed here, marked † in the table: Wilson's score interval for the success rate, else a
percentile bootstrap over the episodes (2000 resamples, seeded).
A missing per-iteration record or image is shown as missing, never invented.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.evaluation.stats import bootstrap_ci, quality_curve, row_statistic, wilson_ci
from agents.reports.html import PALETTE, Chart, Images, Series, esc, fmt, page, svg_chart
from robodraw_core.errors import InputError

# summary metric → (label, per-episode statistic that reproduces it, digits)
METRICS: dict[str, tuple[str, str, int]] = {
    "success_rate": ("success rate", "terminated:mean", 2),
    "median_iterations": ("median executions to acceptance", "iterations:median_ok", 1),
    "mean_iterations": ("mean executions", "iterations:mean", 2),
    "mean_final_iou": ("mean final IoU", "final_iou:mean", 3),
    "mean_final_f1": ("mean final F1", "final_f1:mean", 3),
    "mean_final_f1_tolerant": ("mean final F1 within 0.3 mm", "final_f1_tolerant:mean", 3),
    "mean_end_reached_fraction": ("free ends reached (±1 mm)", "end_reached_fraction:mean", 2),
    "mean_end_over_mm": ("worst overshoot at a free end (mm)", "end_over_mm:mean", 2),
    "mean_width_error": ("mean |width / target − 1|", "width_error:mean", 3),
    "mean_centreline_mean_mm": ("mean centreline deviation (mm)", "centreline_mean_mm:mean", 3),
    "mean_centreline_p95_mm": ("worst stroke's p95 deviation (mm)", "centreline_p95_mm:mean", 2),
    "mean_return": ("mean return", "return:mean", 3),
}


@dataclass
class Figure:
    value: float | None
    ci: tuple[float, float] | None
    computed: bool  # the CI was computed by the report, not given


@dataclass
class Policy:
    name: str
    episodes: list[dict[str, Any]]
    summary: dict[str, Figure] = field(default_factory=dict)
    source: str = ""
    training_log: Path | None = None


def _figure(given: Any, rows: list[dict[str, Any]], metric: str, where: str) -> Figure:
    spec = METRICS[metric][1] if metric in METRICS else None
    if isinstance(given, dict):
        value = given.get("value", given.get("mean", given.get("median")))
        ci = given.get("ci")
        if ci is None and given.get("ci_low") is not None and given.get("ci_high") is not None:
            ci = [given["ci_low"], given["ci_high"]]
        if ci is not None:
            if not (isinstance(ci, (list, tuple)) and len(ci) == 2):
                raise InputError(f"{where}.{metric}.ci: expected [low, high], got {ci!r}")
            return Figure(None if value is None else float(value), (float(ci[0]), float(ci[1])), False)
    else:
        value = given
    if value is None and spec:
        value = row_statistic(rows, spec)
    if spec == "terminated:mean" and rows:
        ci_c: tuple[float, float] | None = wilson_ci(sum(bool(r.get("terminated")) for r in rows), len(rows))
    else:
        ci_c = bootstrap_ci(rows, spec) if spec and rows else None
    return Figure(None if value is None else float(value), ci_c, ci_c is not None)


def _find_training_log(source: str, base: Path) -> Path | None:
    """A TensorBoard log beside a trained model (``model.zip``), if there is one."""
    if not source.endswith(".zip"):
        return None
    # evaluate records the path as given on its command line: relative to where it ran, which
    # is most often where the JSON is written, or the current directory
    cands = [Path(source)] if Path(source).is_absolute() else [base / source, Path.cwd() / source]
    model = next((c for c in cands if c.is_file()), cands[0])
    d = model.parent
    meta = d / "model.json"
    if meta.is_file():
        try:
            tb = json.loads(meta.read_text()).get("tensorboard_log")
        except json.JSONDecodeError:
            tb = None
        if tb:
            p = Path(tb) if Path(tb).is_absolute() else d / tb
            if p.exists():
                return p
    for name in ("tb", "tensorboard", "logs"):
        if (d / name).is_dir():
            return d / name
    if d.is_dir() and any(d.glob("**/events.out.tfevents.*")):
        return d
    return None


def load_compare(path: str | Path) -> list[Policy]:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: malformed JSON: {exc}") from None
    base = p.resolve().parent
    if isinstance(data, dict) and "policies" in data:
        raw = data["policies"]
    elif isinstance(data, dict) and ("per_episode" in data or "episodes" in data):
        raw = [data]
    elif isinstance(data, list):
        raw = data
    else:
        raise InputError(f"{p}: expected a compare JSON (an object with 'policies'), an evaluate "
                         f"output (with 'per_episode') or a list of those; got {type(data).__name__}"
                         + (f" with keys {sorted(data)[:8]}" if isinstance(data, dict) else ""))
    if not isinstance(raw, list) or not raw:
        raise InputError(f"{p}: 'policies' must be a non-empty list")
    out = []
    for k, d in enumerate(raw):
        where = f"{p}: policies[{k}]"
        if not isinstance(d, dict):
            raise InputError(f"{where}: expected an object, got {type(d).__name__}")
        name = d.get("name", d.get("policy"))
        if not name:
            raise InputError(f"{where}: missing 'name' (or 'policy')")
        eps = d.get("episodes")
        if not isinstance(eps, list):  # evaluate's output: "episodes" is the count
            eps = d.get("per_episode")
        if not isinstance(eps, list):
            raise InputError(f"{where}: missing 'episodes' (or 'per_episode'): a list of episode records")
        for i, e in enumerate(eps):
            if not isinstance(e, dict):
                raise InputError(f"{where}.episodes[{i}]: expected an object, got {type(e).__name__}")
        given = dict(d.get("summary", {}))
        for m in METRICS:
            if m not in given and d.get(m) is not None:
                given[m] = d[m]
        summary = {m: _figure(given.get(m), eps, m, where) for m in METRICS}
        summary = {m: f for m, f in summary.items() if f.value is not None}
        for m, g in given.items():
            if m not in summary and (isinstance(g, (int, float, dict))):
                summary[m] = _figure(g, eps, m, where)
        src = str(d.get("source", d.get("policy", name)))
        tl = d.get("training_log")
        log = (Path(tl) if Path(tl).is_absolute() else base / tl) if tl else _find_training_log(src, base)
        out.append(Policy(name=str(name), episodes=[_resolve_paths(e, base) for e in eps], summary=summary,
                          source=src, training_log=log))
    return out


def _resolve_paths(e: dict[str, Any], base: Path) -> dict[str, Any]:
    e = dict(e)
    for k in ("final_image", "run_dir"):
        if e.get(k):
            q = Path(e[k])
            e[k] = q if q.is_absolute() else base / q
    return e


def final_image(e: dict[str, Any]) -> Path | None:
    if e.get("final_image") and Path(e["final_image"]).is_file():
        return Path(e["final_image"])
    if e.get("run_dir"):
        its = sorted(Path(e["run_dir"]).glob("iter_*/overlap.png"))
        if its:
            return its[-1]
    return None


def _table(pols: list[Policy]) -> str:
    metrics = [m for m in METRICS if any(m in p.summary for p in pols)]
    metrics += sorted({m for p in pols for m in p.summary} - set(metrics))
    head = "".join(f"<th>{esc(METRICS.get(m, (m,))[0])}</th>" for m in metrics)
    rows = []
    for p in pols:
        cells = []
        for m in metrics:
            f = p.summary.get(m)
            d = METRICS.get(m, ("", "", 3))[2]
            if f is None or f.value is None:
                cells.append("<td>—</td>")
                continue
            ci = f" [{f.ci[0]:.{d}f}, {f.ci[1]:.{d}f}]{'†' if f.computed else ''}" if f.ci else ""
            cells.append(f'<td data-metric="{esc(m)}">{f.value:.{d}f}<span class="sub">{ci}</span></td>')
        rows.append(f'<tr><th class="l">{esc(p.name)}</th><td>{len(p.episodes)}</td>{"".join(cells)}</tr>')
    return (f'<table class="policies"><tr><th class="l">policy</th><th>episodes</th>{head}</tr>'
            f'{"".join(rows)}</table><p class="sub">[low, high]: 95 % confidence interval; † computed '
            "by this report because the input gave none: Wilson score interval for the success rate, "
            "else a percentile bootstrap over episodes (2000 resamples, seed 0).</p>")


def _curves(pols: list[Policy]) -> str:
    charts = []
    for metric, label in (("iou", "IoU"), ("f1", "F1"), ("junction_fraction", "junctions connected (fraction)")):
        ser = []
        for k, p in enumerate(pols):
            q = quality_curve(p.episodes, metric)
            if q is not None:
                xs, mean, lo, hi = q
                ser.append(Series(p.name, xs, mean, PALETTE[k % len(PALETTE)], band=(lo, hi)))
        if ser:
            charts.append(svg_chart(Chart(f"{label} vs executions (mean, 95 % CI)", ser,
                                          y_range=(0.0, 1.0), width=380, height=250)))
    if not charts:
        return ("<p class='sub'>This file holds no per-execution records (<code>per_iteration</code>), "
                "so there is no quality-vs-executions plot.</p>")
    return ('<div class="charts">' + "".join(charts) + "</div><p class='sub'>An episode that stopped early "
            "keeps its last value.</p>")


def _grid(pols: list[Policy], img: Images) -> str:
    rows: dict[str, dict[str, dict[str, Any]]] = {}
    for p in pols:
        for e in p.episodes:
            key = str(e.get("drawing") or f"seed {e.get('seed', '?')}")
            if key in rows and p.name in rows[key]:
                key = f"{key} (seed {e.get('seed', '?')})"
            rows.setdefault(key, {})[p.name] = e
    out = [f'<div class="grid" style="grid-template-columns:110px repeat({len(pols)},minmax(140px,240px))">',
           "<div></div>", *(f"<div><b>{esc(p.name)}</b></div>" for p in pols)]
    for key, by in rows.items():
        out.append(f'<div class="cell"><b>{esc(Path(key).name if "/" in key else key)}</b></div>')
        for p in pols:
            e = by.get(p.name)
            if e is None:
                out.append('<div class="cell"><div class="missing">not run</div></div>')
                continue
            ok = bool(e.get("terminated"))
            cap = (f"{'accepted' if ok else esc(e.get('reason') or 'not accepted')} after "
                   f"{fmt(e.get('iterations'))} · IoU {fmt(e.get('final_iou'), 3)}"
                   + (f" · J {e['junctions_connected']}/{e['junctions_total']}" if "junctions_total" in e else ""))
            im = final_image(e)
            pic = (f'<img src="{img.src(im)}" alt="{esc(p.name)} {esc(key)}" loading="lazy">' if im is not None
                   else '<div class="missing">no image recorded</div>')
            page_of_run = Path(e["run_dir"]) / "report.html" if e.get("run_dir") else None
            if page_of_run is not None and page_of_run.is_file():
                rel = Path(os.path.relpath(page_of_run.resolve(), img.out_dir)).as_posix()
                pic = f'<a href="{esc(rel)}" title="this run\'s report">{pic}</a>'
            out.append(f'<div class="cell {"pass" if ok else "fail"}">{pic}{cap}</div>')
    out.append("</div>")
    return "".join(out)


def _training(pols: list[Policy]) -> str:
    from agents.reports.tensorboard import read_scalars

    parts = []
    for k, p in enumerate(pols):
        if p.training_log is None:
            continue
        link = Path(p.training_log).resolve()
        curve = ""
        scalars = read_scalars(p.training_log)
        tag = next((t for t in ("rollout/ep_rew_mean", "train/loss") if t in scalars), None)
        if tag:
            steps, vals = zip(*scalars[tag])
            curve = svg_chart(Chart(f"{p.name}: {tag}", [Series(tag, steps, vals, PALETTE[k % len(PALETTE)])],
                                    x_label="timesteps", width=420, height=240))
        parts.append(f"<h3>{esc(p.name)}</h3>{curve}<p>training log: <a href=\"{esc(link.as_uri())}\">"
                     f"{esc(link)}</a>; open it with <code>tensorboard --logdir {esc(link)}</code></p>")
    return "<h2>Training</h2>" + "".join(parts) if parts else ""


def render_compare(pols: list[Policy], out: Path, source: Path, embed: bool = True) -> str:
    img = Images(out, embed=embed)
    title = f"robodraw comparison: {', '.join(p.name for p in pols)}"
    body = (f"<h1>{esc(title)}</h1><p class='sub'>from {esc(source.resolve())}</p>"
            f"<h2>Policies</h2>{_table(pols)}"
            f"<h2>Quality vs executions</h2>{_curves(pols)}"
            f"<h2>Final executions</h2><p class='sub'>one row per drawing, one column per policy; a red "
            f"frame is an episode that was not accepted.</p>{_grid(pols, img)}"
            f"{_training(pols)}")
    return page(title, body)


def write_compare_report(path: str | Path, out: str | Path | None = None, embed: bool = True) -> Path:
    src = Path(path)
    pols = load_compare(src)
    dest = Path(out) if out is not None else src.with_suffix(".html")
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(dest.name + ".tmp")
    tmp.write_text(render_compare(pols, dest, src, embed=embed), encoding="utf-8")
    tmp.replace(dest)
    return dest
