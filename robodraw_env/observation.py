"""The observation ("the rectified overlap"): overlap channels, the nodes table, the globals.

Modelled on HighwayEnv's observation types: one class owns both the space and how an episode
is turned into a point of it, so the two cannot drift apart.
"""

from __future__ import annotations

import cv2
import numpy as np
from gymnasium import spaces

from planners.types import DrawingPlan
from robodraw_env.env_config import EnvConfig
from robodraw_env.episode import Episode
from robodraw_env.task import NodeStatus, width_ratio

NODE_FEATURES = ("present", "kind", "x", "y", "radius", "ok", "gap", "elongation", "merged")
GLOBAL_FEATURES = ("thickness", "too_thin", "too_thick", "iou", "f1", "z", "iteration",
                   "width_ratio", "connected", "covered", "threshold", "target_width",
                   "prev_z", "prev_width_ratio")
TARGET_WIDTH_SCALE_MM = 5.0
#: stroke-end errors (mm, past the tip positive) are mapped 0.5 ± error / (2 × this)
END_SCALE_MM = 5.0
#: the per-stroke table's columns before the K stations' lateral deviations and offsets
STROKE_BASE_FEATURES = ("present", "measured", "length", "coverage", "width_ratio",
                        "target_width", "dz", "deviation", "start_error", "end_error",
                        "start_slot", "end_slot", "mm_per_px")


def stroke_features(stations: int) -> tuple[str, ...]:
    """The per-stroke table's columns for K stations: the base columns, the measured lateral
    deviation at each station (``lateral_k``), then the offset applied there (``offset_k``)."""
    return (*STROKE_BASE_FEATURES, *(f"lateral_{k}" for k in range(stations)),
            *(f"offset_{k}" for k in range(stations)))


def stations_of(n_features: int) -> int:
    """K from the width of a strokes table."""
    return (n_features - len(STROKE_BASE_FEATURES)) // 2


def _squash(x: float) -> float:
    """Map a non-negative ratio to [0, 1): keeps the observation bounded and monotone."""
    x = max(0.0, float(x))
    return x / (1.0 + x) if np.isfinite(x) else 1.0


class OverlapObservation:
    """``Dict(overlap, nodes, globals)`` of an episode (see :class:`RoboDrawEnv`'s docstring)."""

    def __init__(self, config: EnvConfig) -> None:
        self.config = config

    def space(self) -> spaces.Dict:
        """The observation space: everything in [0, 255] (overlap) or [0, 1] (the rest)."""
        c = self.config
        j, s = c.j_max, c.obs_size
        d = {
            "overlap": spaces.Box(0, 255, (3, s, s), np.uint8),
            "nodes": spaces.Box(0.0, 1.0, (j, len(NODE_FEATURES)), np.float32),
            "globals": spaces.Box(0.0, 1.0, (len(GLOBAL_FEATURES),), np.float32),
        }
        if c.action == "strokes":
            d["strokes"] = spaces.Box(0.0, 1.0, (c.s_max, len(stroke_features(c.stations))),
                                      np.float32)
        return spaces.Dict(d)

    def observe(self, ep: Episode) -> dict[str, np.ndarray]:
        """The episode's current assessment as an observation."""
        status = ep.node_status()
        obs = {"overlap": self.overlap_channels(ep, status),
               "nodes": self.nodes_table(ep, status), "globals": self.global_features(ep)}
        if self.config.action == "strokes":
            obs["strokes"] = self.strokes_table(ep)
        return obs

    def strokes_table(self, ep: Episode) -> np.ndarray:
        """One row per stroke slot (HighwayEnv style, ``present`` first); absent slots are
        zeros. Signed figures (offsets, end errors, Δz) are centred on 0.5."""
        c = self.config
        k = c.stations
        plan: DrawingPlan = ep.plan
        a = ep.assessment
        ppm = float(plan.px_per_mm)
        diag = float(np.hypot(*plan.image_shape))
        out = np.zeros((c.s_max, len(stroke_features(k))), np.float64)
        slot_of = {jid: i for i, slot in enumerate(ep.slots) for jid in slot}
        for row, sid in enumerate(ep.stroke_slots):
            st = plan.stroke_by_id(sid)
            m = a.strokes.get(sid)
            lat = (np.zeros(k) if m is None or not m.measured
                   else np.nan_to_num(m.lateral_px / ppm, nan=0.0))
            off = np.zeros(k) if st.lateral_mm is None else st.lateral_mm
            errs = []
            for which in ("start", "end"):
                e = a.ends.get((sid, which))
                if e is not None:
                    errs.append(e.signed_px / ppm)
                else:  # an end at a junction: the gap the thesis's assessment measured there
                    errs.append(-float(a.end_gap_px.get((sid, which), 0.0)) / ppm)
            measured = m is not None and m.measured
            out[row] = (
                1.0, float(measured), st.length_px / max(diag, 1.0),
                m.coverage if measured else 0.0,
                (m.width_ratio / 2.0) if measured else 0.0,
                (m.target_width_px / ppm / TARGET_WIDTH_SCALE_MM) if measured else 0.0,
                0.5 + st.dz_mm / (2.0 * max(c.dz_stroke_range_mm, 1e-9)),
                (m.deviation_p95_px / ppm / (2.0 * c.lateral_max_mm)) if measured else 0.0,
                0.5 + errs[0] / (2.0 * END_SCALE_MM), 0.5 + errs[1] / (2.0 * END_SCALE_MM),
                *((slot_of[n] + 1.0) / (c.j_max + 1.0) if n in slot_of else 0.0
                  for n in (st.start_node, st.end_node)),
                1.0 / ppm,
                *(0.5 + lat / (2.0 * c.lateral_max_mm)),
                *(0.5 + off / (2.0 * max(c.lateral_range_mm, 1e-9))),
            )
        return np.clip(out, 0.0, 1.0).astype(np.float32)

    def nodes_table(self, ep: Episode, status: NodeStatus) -> np.ndarray:
        """One row per node slot (a slot's merged nodes averaged); absent slots are zeros."""
        c = self.config
        plan: DrawingPlan = ep.plan
        h, w = plan.image_shape
        by_id = {j.id: j for j in plan.junctions}
        rows = []
        for slot in ep.slots:
            js = [by_id[jid] for jid in slot]
            xy = np.mean([j.xy for j in js], axis=0)
            elong = [plan.elongation_px.get(e, 0.0) for j in js for e in j.ends] or [0.0]
            rows.append((
                1.0,
                np.mean([j.kind == "free_end" for j in js]),
                xy[0] / max(w, 1),
                xy[1] / max(h, 1),
                np.mean([j.radius for j in js]) / 20.0,
                np.mean([status[j.id][0] for j in js]),
                max(status[j.id][1] for j in js) / (2 * c.dl_max_px),
                max(elong) / max(c.max_elongation_px, 1e-9),
                len(js) / 8.0,
            ))
        nodes = np.zeros((c.j_max, len(NODE_FEATURES)), np.float32)
        if rows:
            nodes[: len(rows)] = np.clip(np.asarray(rows, np.float64), 0.0, 1.0)
        return nodes

    def global_features(self, ep: Episode) -> np.ndarray:
        """The whole-drawing features, in the order of :data:`GLOBAL_FEATURES`."""
        c = self.config
        plan: DrawingPlan = ep.plan
        a = ep.assessment
        conn = a.junction_connected
        cov = a.end_covered
        ratio = width_ratio(a)
        hist = ep.history
        prev = hist[-2] if len(hist) >= 2 else (plan.z_offset_mm, ratio)
        glob = np.array([
            _squash(a.thickness_ratio), float(a.too_thin), float(a.too_thick), a.iou, a.f1,
            (plan.z_offset_mm - c.z_min_mm) / (c.z_max_mm - c.z_min_mm),
            min(1.0, ep.executions / c.max_iterations),
            min(1.0, ratio / 2.0),
            float(np.mean(list(conn.values()))) if conn else 1.0,
            float(np.mean(list(cov.values()))) if cov else 1.0,
            _squash(c.thickness_threshold),
            a.target_width_px / plan.px_per_mm / TARGET_WIDTH_SCALE_MM,
            # the execution before this one (this one's own values after the first): how
            # the width answered the last change of depth — the brush's slope (Fig 4.14)
            (prev[0] - c.z_min_mm) / (c.z_max_mm - c.z_min_mm),
            min(1.0, prev[1] / 2.0),
        ], np.float32)
        return np.clip(glob, 0.0, 1.0).astype(np.float32)

    def overlap_channels(self, ep: Episode, status: NodeStatus) -> np.ndarray:
        """Target ink, rectified execution ink and node discs, resized to ``obs_size``."""
        s = self.config.obs_size
        target = ep.drawing.ink.astype(np.uint8) * 255
        executed = np.asarray(ep.rectified).astype(np.uint8) * 255
        discs = node_disc_image(ep.plan, status, target.shape)
        chans = [cv2.resize(x, (s, s), interpolation=cv2.INTER_AREA)
                 for x in (target, executed, discs)]
        return np.stack(chans, 0).astype(np.uint8)


def node_disc_image(plan: DrawingPlan, status: NodeStatus, shape: tuple[int, ...]) -> np.ndarray:
    """A disc per node: 255 where the node fails (disconnected / uncovered), 96 where it holds."""
    img = np.zeros(shape, np.uint8)
    for j in plan.junctions:
        r = max(2, round(j.radius * (1.0 if j.kind == "junction" else 1.5)))
        cv2.circle(img, (round(j.xy[0]), round(j.xy[1])), r, 96 if status[j.id][0] else 255, -1)
    return img
