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
        j, s = self.config.j_max, self.config.obs_size
        return spaces.Dict({
            "overlap": spaces.Box(0, 255, (3, s, s), np.uint8),
            "nodes": spaces.Box(0.0, 1.0, (j, len(NODE_FEATURES)), np.float32),
            "globals": spaces.Box(0.0, 1.0, (len(GLOBAL_FEATURES),), np.float32),
        })

    def observe(self, ep: Episode) -> dict[str, np.ndarray]:
        """The episode's current assessment as an observation."""
        status = ep.node_status()
        return {"overlap": self.overlap_channels(ep, status),
                "nodes": self.nodes_table(ep, status), "globals": self.global_features(ep)}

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
