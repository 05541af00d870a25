"""``robodraw report RUN_DIR``: one HTML page to page through a run's executions.

Reads only what a run directory holds (see :mod:`agents.run_log.record`), so it works for sim and
hardware runs alike, for old run directories, and for a run still in progress (it shows the
executions that are complete). Per execution: the captured, rectified and overlap images,
z, the metrics, the action (Δz and Δl per node), and a node table (connected / covered,
gap in px, elongation so far). A slider, buttons and the arrow keys step through the
executions; ``report.html#exec=3`` opens execution 3 (without scrolling to it).
"""

from __future__ import annotations

import json
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.reports.html import PALETTE, Chart, Images, Series, esc, fmt, page, svg_chart
from agents.run_log.record import RunLog
from planners.types import DrawingPlan
from robodraw_core.errors import InputError


@dataclass
class Node:
    id: int
    kind: str  # "junction" | "free_end"
    xy: tuple[float, float]
    radius: float
    slot: int | None
    ok: bool
    gap_px: float | None  # None where the assessment does not measure one (junctions)
    elongation_px: float  # the largest elongation of its stroke ends, as drawn in this execution
    ends: list[tuple[int, str, float]]  # (stroke, end, elongation px)
    dl_px: float = 0.0  # the Δl this execution's action gave its slot


@dataclass
class Execution:
    index: int
    dir: Path
    entry: dict[str, Any]
    assessment: dict[str, Any]
    nodes: list[Node]
    dz_requested_mm: float | None
    dz_applied_mm: float | None
    images: dict[str, Path] = field(default_factory=dict)
    rectification: dict[str, Any] | None = None  # how the camera picture was registered (vision)


def _read_json(p: Path) -> Any:
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: malformed JSON: {exc}") from None


def _slots(d: Path, plan: DrawingPlan, env_config: dict[str, Any]) -> list[list[int]]:
    """The node slots of the action: recorded by newer runs, recomputed for older ones."""
    p = d / "nodes.json"
    if p.is_file():
        return [[int(i) for i in s] for s in _read_json(p)["slots"]]
    from planners.nodes import node_slots

    return node_slots(plan, int(env_config.get("j_max", 48)), str(env_config.get("node_overflow", "merge")))


def _nodes(plan: DrawingPlan, a: dict[str, Any], slots: list[list[int]],
           dl: np.ndarray | None) -> list[Node]:
    """Per node: the same status the env computes (``RoboDrawEnv.node_status``), from the files."""
    slot_of = {jid: k for k, s in enumerate(slots) for jid in s}
    conn = a.get("junction_connected", {})
    cov = a.get("end_covered", {})
    gaps = a.get("end_gap_px", {})
    out = []
    for j in plan.junctions:
        keys = [f"{sid}:{e}" for sid, e in j.ends]
        measured = [float(gaps[k]) for k in keys if k in gaps]
        if j.kind == "junction":
            ok = bool(conn.get(str(j.id), True))
        else:
            ok = all(bool(cov.get(k, True)) for k in keys)
        ends = [(int(sid), str(e), float(plan.elongation_px.get((sid, e), 0.0))) for sid, e in j.ends]
        slot = slot_of.get(j.id)
        out.append(Node(id=j.id, kind=j.kind, xy=(float(j.xy[0]), float(j.xy[1])), radius=float(j.radius),
                        slot=slot, ok=ok, gap_px=max(measured) if measured else None,
                        elongation_px=max((x for *_, x in ends), default=0.0), ends=ends,
                        dl_px=float(dl[slot]) if dl is not None and slot is not None and slot < len(dl)
                        else 0.0))
    order = {jid: k for k, s in enumerate(slots) for jid in s}
    out.sort(key=lambda n: (order.get(n.id, 10**6), n.id))
    return out


@dataclass
class Run:
    dir: Path
    meta: dict[str, Any]
    executions: list[Execution]
    summary: dict[str, Any] | None
    in_flight: bool  # a half-written execution folder: the run is in progress or died mid-execution

    @property
    def env_config(self) -> dict[str, Any]:
        return dict(self.meta.get("env_config", {}))


def load_run(run_dir: str | Path) -> Run:
    """Everything the report shows, from the files alone."""
    log = RunLog(run_dir)
    meta = log.meta()
    cfg = dict(meta.get("env_config", {}))
    dz_max = float(cfg.get("dz_max_mm", 0.6))
    dl_max = float(cfg.get("dl_max_px", 6.0))
    execs: list[Execution] = []
    slots: list[list[int]] | None = None
    prev_z: float | None = None
    for e in log.entries():
        d = log.dir / f"iter_{int(e['index']):02d}"
        info = _read_json(d / "assessment.json") if (d / "assessment.json").is_file() else {}
        plan = DrawingPlan.load(d / "plan.json")
        if slots is None or (d / "nodes.json").is_file():
            slots = _slots(d, plan, cfg)
        act = np.clip(np.asarray(e["action"], float), -1.0, 1.0) if e.get("action") is not None else None
        dl = act[1:] * dl_max if act is not None else None
        z = float(e["z_mm"])
        execs.append(Execution(
            index=int(e["index"]), dir=d, entry=e, assessment=dict(info.get("assessment", {})),
            nodes=_nodes(plan, info.get("assessment", {}), slots, dl),
            dz_requested_mm=float(act[0] * dz_max) if act is not None else None,
            dz_applied_mm=(z - prev_z) if act is not None and prev_z is not None else None,
            images={k: d / f"{k}.png" for k in ("captured", "rectified", "overlap")
                    if (d / f"{k}.png").is_file()},
            rectification=info.get("rectification"),
        ))
        prev_z = z
    summary = _read_json(log.dir / "summary.json") if (log.dir / "summary.json").is_file() else None
    in_flight = any(log.dir.glob(".iter_*.tmp"))
    return Run(dir=log.dir, meta=meta, executions=execs, summary=summary, in_flight=in_flight)


def reproduce_command(meta: dict[str, Any]) -> tuple[str, bool]:
    """The command that reproduces the run, and whether it was recorded (else reconstructed)."""
    if meta.get("command"):
        cmd = meta["command"]
        return (shlex.join(cmd) if isinstance(cmd, list) else str(cmd)), True
    cfg = meta.get("env_config", {})
    parts = ["robodraw", "run", str(meta.get("drawing", "")), "--policy", str(meta.get("policy", "rule")),
             "--seed", str(meta.get("seed", 0)), "--env-id", str(meta.get("env_id", "robodraw/Draw-v0")),
             "--backend", str(meta.get("backend", "sim"))]
    if "max_iterations" in cfg:
        parts += ["--max-iterations", str(cfg["max_iterations"])]
    return shlex.join(parts), False


# --- HTML ------------------------------------------------------------------------------------

def _status(run: Run) -> str:
    if not run.executions:
        return '<span class="bad">no complete execution yet</span>'
    last = run.executions[-1].entry
    n = len(run.executions)
    if last.get("reason") == "accepted" or (run.summary or {}).get("terminated"):
        return f'<span class="ok">accepted</span> after {n} execution{"s" if n != 1 else ""}'
    if run.summary is not None:
        return f'<span class="bad">not accepted</span> ({esc(run.summary.get("reason", ""))}) after {n} executions'
    if last.get("reason"):
        return f'<span class="bad">stopped</span> ({esc(last["reason"])}) after {n} executions'
    return (f'<span class="bad">in progress or interrupted</span>: {n} execution{"s" if n != 1 else ""} '
            "complete so far" + (" (one being written)" if run.in_flight else ""))


def _node_overlay(nodes: list[Node], shape: tuple[int, int], labels: bool = True, neutral: bool = False) -> str:
    """SVG over an image in the target's frame: a circle per node, hover for its status.

    ``neutral`` draws the plan's labels without an execution's status colours (thesis Fig 5.6).
    """
    h, w = shape
    fs, sw = max(9.0, w / 34), max(1.5, w / 290)  # readable when the picture is shown ~1/3 page wide
    out = [f'<svg class="nodes" viewBox="0 0 {w} {h}" preserveAspectRatio="none" xmlns="http://www.w3.org/2000/svg" '
           f'font-size="{fs:.1f}" stroke-width="{sw:.1f}">']
    for n in nodes:
        colour = ("#00a000" if n.ok else "#e00000") if n.kind == "junction" else ("#3070d0" if n.ok else "#ff8c00")
        if neutral:
            colour = "#222" if n.kind == "junction" else "#777"
        r = max(4.0, n.radius + 3)
        what = ("connected" if n.ok else "NOT connected") if n.kind == "junction" else \
            ("covered" if n.ok else "NOT covered")
        name = f"{'junction' if n.kind == 'junction' else 'free end'} {n.id}"
        if neutral:
            ends = ", ".join(f"{sid}:{e}" for sid, e, _ in n.ends)
            tip = f"{name}: stroke ends {ends}" + (f"; action slot {n.slot}" if n.slot is not None else "")
        else:
            tip = (f"{name}: {what}" + (f"; gap {n.gap_px:.1f} px" if n.gap_px is not None else "")
                   + f"; elongation so far {n.elongation_px:.1f} px"
                   + (f"; Δl this step {n.dl_px:+.1f} px" if n.dl_px else "")
                   + (f"; slot {n.slot}" if n.slot is not None else ""))
        out.append(f'<circle class="node" data-node="{n.id}" cx="{n.xy[0]:.1f}" cy="{n.xy[1]:.1f}" '
                   f'r="{r:.1f}" stroke="{colour}"><title>{esc(tip)}</title></circle>')
        if labels:
            out.append(f'<text x="{n.xy[0] + 0.7 * r + 1:.1f}" y="{n.xy[1] - 0.7 * r:.1f}" fill="{colour}" '
                       f'stroke-width="{fs / 4:.1f}">{n.id}</text>')
    out.append("</svg>")
    return "".join(out)


def _metrics_table(ex: Execution) -> str:
    e, a = ex.entry, ex.assessment
    rows = [
        ("z_mm", "z (mm)", fmt(e.get("z_mm"), 2)),
        ("iou", "IoU", fmt(e.get("iou"), 4)),
        ("f1", "F1", fmt(e.get("f1"), 4)),
        *([("f1_tolerant", "F1 within 0.3 mm", fmt(e.get("f1_tolerant"), 4))]
          if e.get("f1_tolerant") is not None else []),
        *([("faithful", "looks like the target (faithful criterion)",
            fmt(bool(e.get("faithful")))
            + "".join(f"<br><span class='sub'>{esc(r)}</span>"
                      for r in e.get("faithful_reasons") or []))]
          if e.get("faithful") is not None else []),
        *([("strokes", "width error · centreline (mean / worst p95) · free ends reached",
            f"{fmt(e.get('width_error'), 3)} · {fmt(e.get('centreline_mean_mm'), 3)} / "
            f"{fmt(e.get('centreline_p95_mm'), 2)} mm · {fmt(e.get('ends_reached'))} / "
            f"{fmt(e.get('ends_free'))}")] if e.get("width_error") is not None else []),
        ("thickness_ratio", "O_r / R_o", fmt(e.get("thickness_ratio"), 4)),
        ("O_r", "O_r (px, extra ink)", fmt(a.get("O_r"))),
        ("R_o", "R_o (px, missing ink)", fmt(a.get("R_o"))),
        ("width_px", "line width (px)", fmt(a.get("width_px"), 2)
         + (f" / target {fmt(a.get('target_width_px'), 2)}" if "target_width_px" in a else "")),
        ("junctions", "junctions connected", f"{fmt(e.get('junctions_connected'))} / {fmt(e.get('junctions_total'))}"),
        ("ends", "ends covered", f"{fmt(e.get('ends_covered'))} / {fmt(e.get('ends_total'))}"),
        ("accepted", "accepted", fmt(bool(e.get("accepted")))),
    ]
    if e.get("nodes_merged"):
        rows.append(("nodes_merged", "nodes merged into shared slots", fmt(e["nodes_merged"])))
    r = ex.rectification
    if r:
        rows.append(("rectification", "rectification",
                     f"{esc(r.get('method', '?'))}: {fmt(r.get('n_correspondences'))} correspondences, "
                     f"cost {fmt(r.get('initial_cost'), 2)} → {fmt(r.get('cost'), 2)}"
                     + ("" if r.get("converged", True) else " (not converged)")))
    if e.get("aborted"):
        rows.append(("aborted", "executor aborted", esc(e["aborted"])))
    body = "".join(f'<tr><th class="l">{esc(label)}</th><td data-metric="{k}">{v}</td></tr>'
                   for k, label, v in rows)
    reasons = a.get("reasons") or []
    why = ("<p class='sub'>not accepted because: " + "; ".join(esc(r) for r in reasons) + "</p>") if reasons else ""
    return f'<div><h3>Metrics</h3><table class="metrics">{body}</table>{why}</div>'


def _action_block(ex: Execution) -> str:
    if ex.dz_requested_mm is None:
        return ('<div><h3>Action</h3><p class="sub">the preliminary scheme: no correction '
                "before this execution</p></div>" if ex.index == 1 else
                '<div><h3>Action</h3><p class="sub">not recorded (first execution after a resume)</p></div>')
    moved = [n for n in ex.nodes if n.dl_px]
    by_slot: dict[int, list[Node]] = {}
    for n in moved:
        by_slot.setdefault(int(n.slot or 0), []).append(n)
    rows = "".join(f'<tr><td>{s}</td><td class="l">{", ".join(str(n.id) for n in ns)}</td>'
                   f'<td data-dl="{s}">{ns[0].dl_px:+.2f}</td></tr>' for s, ns in sorted(by_slot.items()))
    applied = (f' (applied {ex.dz_applied_mm:+.2f} mm within [z_min, z_max])'
               if ex.dz_applied_mm is not None and abs(ex.dz_applied_mm - ex.dz_requested_mm) > 1e-6 else "")
    table = (f'<table class="action"><tr><th>slot</th><th class="l">nodes</th><th>Δl (px)</th></tr>{rows}</table>'
             if rows else '<p class="sub">no node elongated</p>')
    return (f'<div><h3>Action</h3><p>Δz = <b data-metric="dz_mm">{ex.dz_requested_mm:+.2f}</b> mm{applied}; '
            f"Δl on {len(by_slot)} slot{'s' if len(by_slot) != 1 else ''}</p>{table}</div>")


def _node_table(ex: Execution) -> str:
    rows = []
    for n in ex.nodes:
        kind = "junction" if n.kind == "junction" else "free end"
        status = ("connected" if n.ok else "open") if n.kind == "junction" else ("covered" if n.ok else "uncovered")
        ends = ", ".join(f"{sid}:{e} {x:.1f}" for sid, e, x in n.ends)
        rows.append(f'<tr class="{"" if n.ok else "open"}" data-node="{n.id}"><td>{n.id}</td>'
                    f'<td class="l">{kind}</td><td>{"—" if n.slot is None else n.slot}</td>'
                    f'<td class="l {"ok" if n.ok else "bad"}">{status}</td><td>{fmt(n.gap_px, 1)}</td>'
                    f'<td title="{esc(ends)}">{n.elongation_px:.1f}</td>'
                    f'<td>{f"{n.dl_px:+.1f}" if n.dl_px else ""}</td></tr>')
    return ('<div><h3>Junctions and free ends</h3><table class="nodes"><tr><th>node</th><th class="l">kind</th>'
            '<th>slot</th><th class="l">status</th><th>gap (px)</th><th>elongation so far (px)</th>'
            f'<th>Δl this step (px)</th></tr>{"".join(rows)}</table>'
            '<p class="sub">gap: the distance from an original stroke tip to the executed ink '
            "(measured at free ends; a junction is judged connected or not). Elongation: the largest of "
            "the node's stroke ends (hover for each end).</p></div>")


def _execution_section(ex: Execution, n_total: int, img: Images, shape: tuple[int, int]) -> str:
    e = ex.entry
    verdict = '<span class="ok">accepted</span>' if e.get("accepted") else ""
    figs = []
    captions = {"captured": "captured (camera)", "rectified": "rectified into the target's frame",
                "overlap": "overlap: target red, execution blue, both purple"}
    for k in ("captured", "rectified", "overlap"):
        if k not in ex.images:
            figs.append(f'<figure><div class="missing">no {k} image</div><figcaption>{captions[k]}</figcaption></figure>')
            continue
        src = img.src(ex.images[k], photo=(k == "captured"))
        if k == "overlap":
            figs.append(f'<figure><div class="ov"><img src="{src}" alt="{k} {ex.index}">'
                        f"{_node_overlay(ex.nodes, shape)}</div><figcaption>{captions[k]}; hover a circle "
                        "for its node</figcaption></figure>")
        else:
            figs.append(f'<figure><img src="{src}" alt="{k} {ex.index}"><figcaption>{captions[k]}</figcaption></figure>')
    return (f'<section class="execution" id="exec-{ex.index}" data-index="{ex.index}">'
            f'<h3>Execution {ex.index} of {n_total}: z = {e.get("z_mm", 0.0):+.2f} mm, IoU '
            f'{e.get("iou", 0.0):.3f}, junctions {e.get("junctions_connected")}/{e.get("junctions_total")} '
            f"{verdict}</h3>"
            f'<div class="imgs">{"".join(figs)}</div>'
            f'<div class="cols">{_metrics_table(ex)}{_action_block(ex)}{_node_table(ex)}</div></section>')


def _progress_charts(run: Run) -> str:
    ex = run.executions
    if not ex:
        return "<p class='sub'>no executions yet</p>"
    x = [e.index for e in ex]
    cfg = run.env_config
    g = [e.entry for e in ex]
    charts = [
        Chart("IoU and F1", [Series("IoU", x, [v.get("iou") for v in g], PALETTE[0]),
                             Series("F1", x, [v.get("f1") for v in g], PALETTE[1], dash="4,3")]
              + ([Series("F1 within 0.3 mm", x, [v.get("f1_tolerant") for v in g], PALETTE[3],
                         dash="2,2")] if any(v.get("f1_tolerant") is not None for v in g) else []),
              y_range=(0.0, 1.0), x_marks=x,
              hlines=[(float(cfg["min_iou"]), "min IoU")] if "min_iou" in cfg else []),
        Chart("thickness O_r / R_o", [Series("O_r/R_o", x, [v.get("thickness_ratio") for v in g], PALETTE[2])],
              x_marks=x, hlines=[(float(cfg[k]), k.replace("_", " ")) for k in ("thickness_threshold",)
                                 if k in cfg]),
        Chart("junctions and ends", [
            Series("junctions connected", x, [v.get("junctions_connected") for v in g], PALETTE[0]),
            Series("junctions", x, [v.get("junctions_total") for v in g], "#999", dash="2,3"),
            Series("ends covered", x, [v.get("ends_covered") for v in g], PALETTE[3]),
        ], x_marks=x),
        Chart("pen height z (mm)", [Series("z", x, [v.get("z_mm") for v in g], PALETTE[4], step=True)],
              x_marks=x),
    ]
    return '<div class="charts">' + "".join(svg_chart(c) for c in charts) + "</div>"


def _order_labels(plan: DrawingPlan) -> str:
    from planners.export_svg import _colour

    h, w = plan.image_shape
    fs = max(9.0, w / 38)
    n = len(plan.strokes)
    out = [f'<g font-family="sans-serif" font-size="{fs:.1f}" font-style="italic" stroke="white" '
           f'stroke-width="{fs / 4:.1f}" paint-order="stroke">']
    for k, st in enumerate(plan.strokes):
        x, y = st.points[len(st.points) // 2]
        out.append(f'<text x="{x + 2:.1f}" y="{y - 3:.1f}" fill="{_colour(k, n)}">#{k + 1}'
                   f"<title>stroke {st.id}, drawn {k + 1} of {n}</title></text>")
    out.append("</g>")
    return "".join(out)


def _preview(run: Run, img: Images) -> str:
    """Target and the preliminary plan: stroke order and labelled junctions (thesis Fig 5.6)."""
    target = run.dir / "target.png"
    parts = []
    if target.is_file():
        parts.append(f'<figure class="pimg" style="width:32%;min-width:240px"><img src="{img.src(target)}" '
                     'alt="target"><figcaption>target drawing</figcaption></figure>')
    first = run.executions[0].dir / "plan.json" if run.executions else None
    if first is not None and first.is_file():
        from planners.export_svg import plan_to_svg

        plan = DrawingPlan.load(first)
        # order numbers go mid-stroke (#k, in the stroke's colour), so that the node labels at the
        # stroke ends stay readable
        svg = plan_to_svg(plan, None, show_numbers=False, show_junctions=True)
        svg = svg.replace("</svg>", _order_labels(plan) + "</svg>")
        svg = svg.replace("<svg ", '<svg preserveAspectRatio="none" style="width:100%;height:auto;display:block;'
                          'border:1px solid #ccc" ', 1)
        nodes = run.executions[0].nodes
        parts.append(f'<figure style="width:32%;min-width:240px"><div class="ov">{svg}'
                     f"{_node_overlay(nodes, tuple(plan.image_shape), neutral=True)}</div><figcaption>plan: {len(plan.strokes)} "
                     "strokes coloured by order (blue first, red last), #k mid-stroke; ○ start, × end; "
                     "node labels as the tables use them</figcaption></figure>")
    last = run.executions[-1] if run.executions else None
    if last is not None and "overlap" in last.images:
        parts.append(f'<figure style="width:32%;min-width:240px"><img src="{img.src(last.images["overlap"])}" '
                     f'alt="last execution"><figcaption>the last execution ({last.index}) over the target'
                     "</figcaption></figure>")
    return '<div class="imgs">' + "".join(parts) + "</div>" if parts else "<p class='sub'>no target yet</p>"


SCRIPT = r"""
(function () {
  var secs = Array.prototype.slice.call(document.querySelectorAll('section.execution'));
  var slider = document.getElementById('exec-slider');
  if (!secs.length || !slider) return;
  document.documentElement.classList.add('js');
  var label = document.getElementById('exec-label');
  var cur = -1;
  function show(i, remember) {
    i = Math.max(0, Math.min(secs.length - 1, i));
    cur = i;
    secs.forEach(function (s, k) { s.hidden = (k !== i); });
    slider.value = String(i);
    var idx = secs[i].getAttribute('data-index');
    label.textContent = 'execution ' + idx + ' of ' + secs.length;
    document.body.setAttribute('data-current', idx);
    document.querySelectorAll('.xmark').forEach(function (m) {
      m.classList.toggle('on', m.getAttribute('data-i') === idx);
    });
    if (remember && history.replaceState) history.replaceState(null, '', '#exec=' + idx);
  }
  function fromHash() {
    var m = /^#exec[=-](\d+)$/.exec(location.hash);
    if (!m) return -1;
    for (var k = 0; k < secs.length; k++) if (secs[k].getAttribute('data-index') === m[1]) return k;
    return -1;
  }
  slider.addEventListener('input', function () { show(parseInt(slider.value, 10), true); });
  document.getElementById('exec-prev').addEventListener('click', function () { show(cur - 1, true); });
  document.getElementById('exec-next').addEventListener('click', function () { show(cur + 1, true); });
  document.addEventListener('keydown', function (ev) {
    if (ev.target === slider || ev.altKey || ev.ctrlKey || ev.metaKey) return;
    var t = ev.target && ev.target.tagName;
    if (t === 'INPUT' || t === 'TEXTAREA') return;
    if (ev.key === 'ArrowRight' || ev.key === 'ArrowDown') { show(cur + 1, true); ev.preventDefault(); }
    else if (ev.key === 'ArrowLeft' || ev.key === 'ArrowUp') { show(cur - 1, true); ev.preventDefault(); }
    else if (ev.key === 'Home') { show(0, true); ev.preventDefault(); }
    else if (ev.key === 'End') { show(secs.length - 1, true); ev.preventDefault(); }
  });
  window.addEventListener('hashchange', function () { var k = fromHash(); if (k >= 0) show(k, false); });
  var lab = document.getElementById('node-labels');
  if (lab) lab.addEventListener('change', function () { document.body.classList.toggle('nolabels', !lab.checked); });
  document.addEventListener('mouseover', function (ev) {
    var el = ev.target.closest ? ev.target.closest('[data-node]') : null;
    document.querySelectorAll('.hl').forEach(function (x) { x.classList.remove('hl'); });
    if (!el) return;
    var sec = el.closest('section.execution') || document;
    sec.querySelectorAll('[data-node="' + el.getAttribute('data-node') + '"]').forEach(function (x) {
      x.classList.add('hl');
    });
  });
  var k0 = fromHash();
  show(k0 >= 0 ? k0 : secs.length - 1, false);
})();
"""


def render_run(run: Run, out: Path, embed: bool = True, refresh_s: float | None = None) -> str:
    img = Images(out, embed=embed)
    m = run.meta
    shape = (580, 580)
    if run.executions:
        shape = tuple(DrawingPlan.load(run.executions[0].dir / "plan.json").image_shape)  # type: ignore[assignment]
    cmd, recorded = reproduce_command(m)
    n = len(run.executions)
    sections = "".join(_execution_section(e, n, img, shape) for e in run.executions)  # type: ignore[arg-type]
    controls = (f'<div class="controls"><button id="exec-prev" title="previous (←)">◀</button>'
                f'<input type="range" id="exec-slider" min="0" max="{max(n - 1, 0)}" value="{max(n - 1, 0)}" '
                f'aria-label="execution"><button id="exec-next" title="next (→)">▶</button>'
                f'<span id="exec-label"></span><label><input type="checkbox" id="node-labels" checked> '
                "node labels</label><span class='sub'>← → keys step, Home/End jump</span></div>")
    in_progress = "" if run.summary is not None else (
        '<p class="warn">This run has no summary yet: it is in progress or was interrupted. The page '
        "shows the executions that are complete; run <code>robodraw report</code> again to refresh it "
        "(or <code>robodraw run --resume</code> to continue the run).</p>")
    title = f"robodraw run: {Path(str(m.get('drawing', ''))).name or run.dir.name}"
    body = (f"<h1>{esc(title)}</h1>"
            f'<p>{_status(run)} · policy <b>{esc(m.get("policy", "?"))}</b> · backend '
            f'<b>{esc(m.get("backend", "?"))}</b> · env <b>{esc(m.get("env_id", "?"))}</b> · seed '
            f'<b>{esc(m.get("seed", "?"))}</b></p>'
            f'<p class="sub">run directory {esc(run.dir.resolve())}</p>{in_progress}'
            f"<h2>Target and plan</h2>{_preview(run, img)}"
            f"<h2>Progress</h2>{_progress_charts(run)}"
            f"<h2>Executions</h2>{controls}{sections or '<p class=sub>none complete yet</p>'}"
            f"<h2>Reproduce</h2><code class='cmd'>{esc(cmd)}</code>"
            f"<p class='sub'>{'as recorded by the run' if recorded else 'reconstructed from run.json (this run predates recorded command lines)'}; "
            "with another <code>--out</code> to keep this run. Same seed and config give the same executions "
            "in simulation.</p>"
            f"<h2>Config</h2><details><summary>run.json (drawing, policy, seed, env config)</summary>"
            f"<pre>{esc(json.dumps(m, indent=1))}</pre></details>")
    if run.summary is not None:
        body += (f"<details><summary>summary.json</summary><pre>{esc(json.dumps(run.summary, indent=1))}"
                 "</pre></details>")
    return page(title, body, SCRIPT, refresh_s=refresh_s if run.summary is None else None)


def report_or_warning(run_dir: str | Path) -> str | None:
    """For ``robodraw run`` / ``demo``: write the report; a failure is said on stderr and does not
    undo the run that was just drawn."""
    import sys

    from robodraw_core.errors import RobodrawError

    try:
        return str(write_run_report(run_dir))
    except (RobodrawError, OSError) as exc:
        print(f"robodraw: the report was not written: {exc}", file=sys.stderr)
        return None


def write_run_report(run_dir: str | Path, out: str | Path | None = None, embed: bool = True,
                     refresh_s: float | None = None) -> Path:
    """Write the run's report (default ``RUN_DIR/report.html``); return its path.

    ``refresh_s``: while the run has no summary, the page reloads itself that often.
    """
    return _write(load_run(run_dir), out, embed, refresh_s)


def _write(run: Run, out: str | Path | None, embed: bool, refresh_s: float | None) -> Path:
    path = Path(out) if out is not None else run.dir / "report.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(render_run(run, path, embed=embed, refresh_s=refresh_s), encoding="utf-8")
    tmp.replace(path)  # a browser refreshing the page never reads half a file
    return path


def watch_run_report(run_dir: str | Path, out: str | Path | None = None, embed: bool = True,
                     every_s: float = 10.0, on_write: Any = None) -> Path:
    """Rewrite the report every ``every_s`` until the run has its summary (e.g. beside a
    hardware run); the page reloads itself meanwhile and stops once the run is done."""
    import time

    seen = None
    while True:
        run = load_run(run_dir)
        state = (len(run.executions), run.summary is not None)
        if state != seen:  # only when something changed: a reader's page is not reset for nothing
            path = _write(run, out, embed, every_s)
            seen = state
            if on_write:
                on_write(path, run)
        if run.summary is not None:
            return path
        time.sleep(every_s)
