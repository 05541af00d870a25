"""The iterative drawing loop as a Gymnasium environment (thesis Fig 5.4)."""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from planners.nodes import node_slots
from planners.types import Drawing, DrawingPlan
from robodraw_core.configio import from_dict, load_config
from robodraw_core.errors import InputError
from robodraw_env.config import EnvConfig
from robodraw_env.corpus import Corpus, load_image_drawing, make_corpus
from robodraw_env.executor import Execution, Executor

NODE_FEATURES = ("present", "kind", "x", "y", "radius", "ok", "gap", "elongation", "merged")
GLOBAL_FEATURES = ("thickness", "too_thin", "too_thick", "iou", "f1", "z", "iteration",
                   "width_ratio", "connected", "covered", "threshold", "target_width",
                   "prev_z", "prev_width_ratio")
TARGET_WIDTH_SCALE_MM = 5.0
_PLAN_CACHE_SIZE = 64


def _squash(x: float) -> float:
    """Map a non-negative ratio to [0, 1): keeps the observation bounded and monotone."""
    x = max(0.0, float(x))
    return x / (1.0 + x) if np.isfinite(x) else 1.0


class RoboDrawEnv(gym.Env):
    """Iterative, vision-corrected robot drawing of a line drawing.

    One step is one full execution of the drawing on a fresh sheet: the correction in the
    action is applied to the drawing plan, the executor (simulated brush or real robot)
    draws it, the camera image is rectified into the target's frame and assessed.

    ## Action Space
    ``Box(-1, 1, (1 + j_max,), float32)``. Element 0 is Δz (scaled by ``dz_max_mm``;
    negative presses deeper). Elements 1.. are Δl per node slot (scaled by ``dl_max_px``):
    every stroke end at the slot's node(s) is elongated along its outward Bezier tangent
    (thesis §5.2B); negative values shorten, never below the planned length. Slots beyond the
    plan's nodes are ignored.

    ## Observation
    A ``Dict`` ("the rectified overlap"):
    - ``overlap``: uint8 ``(3, obs_size, obs_size)``: target ink, rectified execution ink,
      node discs (255 = junction disconnected / end uncovered, 96 = satisfied).
    - ``nodes``: float32 ``(j_max, 9)``: present, kind (0 junction, 1 free end), x, y
      (fractions of the image), MIC radius / 20 px, ok (connected / covered), gap / (2 dl_max),
      elongation so far / max_elongation, merged-node count / 8 — all in [0, 1].
    - ``globals``: float32 ``(14,)``: O_r/R_o squashed to [0, 1), too thin, too thick, IoU,
      F1, z in [z_min, z_max] → [0, 1], iteration fraction, executed/target width / 2,
      connected-junction fraction, covered-end fraction, the thickness threshold squashed,
      the target's line width / 5 mm, and z and the width ratio of the execution before.

    ## Rewards
    Quality gain of this execution over the previous one minus ``reward.execution_cost``
    (each execution costs paper and time), plus ``reward.accept_bonus`` on acceptance.
    Quality = w_overlap · F1 (or IoU) + w_junctions · connected fraction + w_ends · covered
    fraction.

    ## Starting State
    ``reset`` samples (or takes via ``options={"drawing": path | array | Drawing}``) a target,
    plans it (extraction + stroke order, cached per drawing), draws per-episode executor
    parameters from ``np_random`` and executes the preliminary scheme at ``z_initial_mm``.

    ## Episode End
    Terminated when the execution is accepted: O_r/R_o inside [``thickness_threshold``,
    ``thickness_upper``], every junction connected, every end covered (if required) and
    IoU ≥ ``min_iou`` (docs/thesis-errata.md §2: no winning by smearing ink). Truncated at
    ``max_iterations`` executions, or when the executor aborts (e-stop, safety refusal,
    lost connection); ``info["reason"]`` says which.

    ## Arguments
    ``config`` (:class:`EnvConfig`), ``config_path`` (YAML), ``executor`` (default: the
    simulator), ``drawings`` (a :class:`Corpus`, overriding ``config.corpus``), ``render_mode`` (``"rgb_array"``), and any
    ``EnvConfig`` field as a keyword override.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, config: EnvConfig | None = None, *, config_path: str | Path | None = None,
                 executor: Executor | None = None, drawings: Corpus | None = None,
                 render_mode: str | None = None, **overrides: Any) -> None:
        if config is None:
            config = load_config(EnvConfig, config_path) if config_path else EnvConfig()
        if overrides:
            merged = asdict(config)
            merged.update(overrides)
            config = from_dict(EnvConfig, merged)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.corpus = drawings if drawings is not None else make_corpus(
            config.corpus, config.canvas_px, config.line_width_px, config.line_width_px_max,
            config.split)
        self._executor = executor
        self._assess_config = self._make_assess_config()
        j, s = config.j_max, config.obs_size
        self.action_space = spaces.Box(-1.0, 1.0, (1 + j,), np.float32)
        self.observation_space = spaces.Dict({
            "overlap": spaces.Box(0, 255, (3, s, s), np.uint8),
            "nodes": spaces.Box(0.0, 1.0, (j, len(NODE_FEATURES)), np.float32),
            "globals": spaces.Box(0.0, 1.0, (len(GLOBAL_FEATURES),), np.float32),
        })
        self._plans: OrderedDict[str, DrawingPlan] = OrderedDict()
        self._episode: dict[str, Any] | None = None

    # --- construction helpers ----------------------------------------------------------
    @property
    def executor(self) -> Executor:
        if self._executor is None:
            from robodraw_env.sim.config import SimConfig, load_sim_config, training_config
            from robodraw_env.sim.sim_executor import SimExecutor

            c = self.config
            sim_cfg: SimConfig = load_sim_config(c.sim_config) if c.sim_config else SimConfig()
            if not c.render_camera or c.rectification == "oracle":
                sim_cfg = training_config(sim_cfg)
            if not c.randomize:
                sim_cfg = replace(sim_cfg, randomize=replace(sim_cfg.randomize, enabled=False))
            elif c.split != "all":  # brushes and papers of the same split as the drawings
                sim_cfg = replace(sim_cfg, randomize=replace(sim_cfg.randomize, library=c.split))
            self._executor = SimExecutor(sim_cfg)
        return self._executor

    def _make_assess_config(self) -> Any:
        from robodraw_env.vision.assess import AssessConfig

        c = self.config
        return AssessConfig(thickness_threshold=c.thickness_threshold, thickness_upper=c.thickness_upper,
                            min_iou=c.min_iou, require_ends_covered=c.require_ends_covered)

    def _drawing_from_option(self, value: Any) -> Drawing:
        if isinstance(value, Drawing):
            return value
        if isinstance(value, (str, Path)):
            return load_image_drawing(value)
        arr = np.asarray(value)
        if arr.ndim != 2 or arr.size == 0:
            raise InputError(f"options['drawing']: expected a 2-D image array, got shape {arr.shape}")
        ink = arr if arr.dtype == bool else arr < 128
        return Drawing(ink=ink, source="array")

    def plan_for(self, drawing: Drawing) -> DrawingPlan:
        """The preliminary scheme for ``drawing`` (cached: planning is deterministic)."""
        key = hashlib.sha1(np.packbits(drawing.ink).tobytes() + str(drawing.shape).encode()
                           + str(drawing.px_per_mm).encode()).hexdigest()
        if key in self._plans:
            self._plans.move_to_end(key)
        else:
            from planners import plan_drawing
            from robodraw_env.corners import split_hairpins

            plan = plan_drawing(drawing, order="best", allow_reverse=True, rng=np.random.default_rng(0))
            plan = split_hairpins(plan)
            self._plans[key] = plan
            if len(self._plans) > _PLAN_CACHE_SIZE:
                self._plans.popitem(last=False)
        return self._plans[key].copy()

    # --- gym API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        drawing = (self._drawing_from_option(options["drawing"]) if options.get("drawing") is not None
                   else self.corpus.sample(self.np_random))
        plan = self.plan_for(drawing)
        plan.z_offset_mm = float(self.config.z_initial_mm)
        slots = node_slots(plan, self.config.j_max, self.config.node_overflow)
        self.executor.reset(self.np_random)
        calibration = None
        if self.config.z_start == "calibrated":
            calibration = self._calibrate_start(drawing)
            plan.z_offset_mm = calibration["z_start_mm"]
        self._episode = {"drawing": drawing, "plan": plan, "slots": slots, "H": None,
                         "executions": 0, "quality": 0.0, "assessment": None, "rectified": None,
                         "rectification": None, "last_execution": None,
                         "calibration": calibration}
        if options.get("resume") is not None:
            return self._resume(options["resume"])
        execution = self._execute()
        obs = self._observation()
        info = self._info(execution)
        self._episode["quality"] = self._quality(self._episode["assessment"])
        return obs, info

    def _calibrate_start(self, drawing: Drawing) -> dict[str, Any]:
        """The preliminary depth from the brush's calibration curve (thesis Fig 4.14): draw the
        calibration sheet once with this episode's brush, measure width vs z, and start at the
        z whose width matches the target's measured line width."""
        from robodraw_env.sim.calibration import CalibrationLayout, calibrate
        from robodraw_env.vision.assess import _target_info

        c = self.config
        lay = CalibrationLayout(z_mm=tuple(np.round(np.linspace(0.0, c.z_min_mm, 8), 3)),
                                length_mm=30.0)
        crng = np.random.default_rng(self.np_random.integers(2**63))
        from robodraw_env.sim.sim_executor import SimExecutor

        ex = self.executor
        # the sim knows its true H; a real camera is rectified from the sheet's marks
        method = "oracle" if isinstance(ex, SimExecutor) else "dlt"
        cal = calibrate(ex, crng, lay, method=method, reset=False)
        z = np.asarray(cal.z_mm, float)
        w = np.nan_to_num(np.asarray(cal.width_mm, float))
        target_mm = _target_info(drawing.ink).width_px / drawing.px_per_mm
        order = np.argsort(w)
        wz, zz = np.maximum.accumulate(w[order]), z[order]  # width grows as z goes down
        z0 = float(np.interp(target_mm, wz, zz))
        z0 = float(np.clip(z0, c.z_min_mm, c.z_max_mm))
        return {"z_start_mm": z0, "target_width_mm": target_mm, "z_mm": z.tolist(),
                "width_mm": w.tolist()}

    def get_state(self) -> dict[str, Any]:
        """JSON-ready episode state after the last finished execution (for run logs).

        ``reset(seed=same, options={"drawing": same, "resume": state | {"rectified": ink}})``
        continues the episode without re-executing anything: the executor's per-episode
        parameters are drawn again from the same seed, then the plan, the counters and the
        random generator's state are restored.
        """
        ep = self._episode
        assert ep is not None, "call reset() first"
        return {
            "plan": ep["plan"].to_dict(),
            "executions": ep["executions"],
            "quality": ep["quality"],
            "rng_state": self.np_random.bit_generator.state,
            "H": None if ep["H"] is None else np.asarray(ep["H"]).tolist(),
        }

    def _resume(self, state: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        from robodraw_env.vision.assess import assess

        ep = self._episode
        assert ep is not None
        try:
            ep["plan"] = DrawingPlan.from_dict(state["plan"], source="resume state")
            ep["executions"] = int(state["executions"])
            ep["quality"] = float(state["quality"])
            ep["H"] = None if state.get("H") is None else np.asarray(state["H"], float)
            rectified = np.asarray(state["rectified"]).astype(bool)
            self.np_random.bit_generator.state = state["rng_state"]
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"cannot resume: malformed state ({type(exc).__name__}: {exc})") from None
        if rectified.shape != ep["drawing"].shape:
            raise InputError(f"cannot resume: rectified image is {rectified.shape}, "
                             f"the drawing is {ep['drawing'].shape}")
        ep["rectified"] = rectified
        ep["assessment"] = assess(ep["drawing"].ink, rectified, ep["plan"], self._assess_config)
        empty = Execution(captured=rectified.astype(np.uint8) * 255, layout=None)  # type: ignore[arg-type]
        ep["last_execution"] = empty
        return self._observation(), self._info(empty)

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("action contains NaN or inf")
        a = np.clip(a, -1.0, 1.0)
        self.apply_correction(float(a[0]) * self.config.dz_max_mm, a[1:] * self.config.dl_max_px)
        execution = self._execute()
        ep = self._episode
        assessment = ep["assessment"]
        quality = self._quality(assessment)
        r = self.config.reward
        terminated = bool(assessment.accepted) and not execution.aborted
        reward = quality - ep["quality"] - r.execution_cost + (r.accept_bonus if terminated else 0.0)
        ep["quality"] = quality
        info = self._info(execution)
        truncated = False
        if execution.aborted:
            truncated, info["reason"] = True, f"executor aborted: {execution.reason}"
        elif not terminated and ep["executions"] >= self.config.max_iterations:
            truncated, info["reason"] = True, "iteration budget"
        if terminated:
            info["reason"] = "accepted"
        return self._observation(), float(reward), terminated, truncated, info

    def apply_correction(self, dz_mm: float, dl_px: np.ndarray) -> None:
        """Apply Δz (mm) and Δl per slot (px) to the episode's plan, within the configured bounds."""
        ep = self._episode
        assert ep is not None
        plan: DrawingPlan = ep["plan"]
        c = self.config
        plan.z_offset_mm = float(np.clip(plan.z_offset_mm + dz_mm, c.z_min_mm, c.z_max_mm))
        for slot, dl in zip(ep["slots"], np.asarray(dl_px, float)):
            if dl == 0.0:
                continue
            for jid in slot:
                for sid, which in plan.junction_by_id(jid).ends:
                    plan.elongate(sid, which, dl)
                    key = (sid, which)
                    plan.elongation_px[key] = min(plan.elongation_px[key], c.max_elongation_px)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array" or self._episode is None:
            return None
        return self.overlap_picture()

    def close(self) -> None:
        if self._executor is not None:
            self._executor.close()

    # --- internals -----------------------------------------------------------------------
    def _execute(self) -> Execution:
        from robodraw_env.vision.assess import assess

        ep = self._episode
        assert ep is not None
        execution = self.executor.execute(ep["plan"], self.np_random)
        ep["executions"] += 1
        ep["last_execution"] = execution
        target: np.ndarray = ep["drawing"].ink
        if execution.aborted:
            # an aborted execution's picture is not a drawing to learn from or to rectify
            # (no H is cached from it): keep the last assessment, or an empty sheet's
            if ep["assessment"] is None:
                ep["rectified"] = np.zeros_like(target, dtype=bool)
                ep["assessment"] = assess(target, ep["rectified"], ep["plan"], self._assess_config)
            return execution
        executed = self._rectified_ink(execution, target)
        ep["rectified"] = executed
        a = assess(target, executed, ep["plan"], self._assess_config)
        ep["assessment"] = a
        ratio = a.width_px / a.target_width_px if a.target_width_px > 0 else 0.0
        ep.setdefault("history", []).append((ep["plan"].z_offset_mm, ratio))
        return execution

    def _rectified_ink(self, execution: Execution, target: np.ndarray) -> np.ndarray:
        from robodraw_env.vision.binarize import ink_mask
        from robodraw_env.vision.rectify import rectify, warp_to_reference

        ep = self._episode
        assert ep is not None
        mode = self.config.rectification
        if mode == "oracle" or not self.config.render_camera:
            if execution.ink is None:
                raise RuntimeError("oracle rectification needs an executor that reports ground-truth ink")
            return execution.ink > 0.5
        if mode == "oracle_h":
            if execution.H_true is None:
                raise RuntimeError("oracle_h rectification needs the executor's true homography")
            H = execution.H_true
        else:
            if ep["H"] is None:
                rect = rectify(execution.captured, target, layout=execution.layout, method="auto")
                ep["H"], ep["rectification"] = rect.H, rect
            H = ep["H"]
        return ink_mask(warp_to_reference(execution.captured, H, target.shape))

    def _quality(self, a: Any) -> float:
        r = self.config.reward
        overlap = a.f1 if r.metric == "f1" else a.iou
        conn = a.junction_connected
        cov = a.end_covered
        fc = float(np.mean(list(conn.values()))) if conn else 1.0
        fe = float(np.mean(list(cov.values()))) if cov else 1.0
        return r.w_overlap * overlap + r.w_junctions * fc + r.w_ends * fe

    def node_status(self) -> dict[int, tuple[bool, float]]:
        """Node id → (ok, gap px): junction connected / free end covered, and the largest gap."""
        ep = self._episode
        assert ep is not None
        a = ep["assessment"]
        plan: DrawingPlan = ep["plan"]
        out: dict[int, tuple[bool, float]] = {}
        for j in plan.junctions:
            gaps = [float(a.end_gap_px.get((sid, e), 0.0)) for sid, e in j.ends]
            gap = max(gaps) if gaps else 0.0
            if j.kind == "junction":
                ok = bool(a.junction_connected.get(j.id, True))
            else:
                ok = all(bool(a.end_covered.get((sid, e), True)) for sid, e in j.ends)
            out[j.id] = (ok, gap)
        return out

    def _observation(self) -> dict[str, np.ndarray]:
        ep = self._episode
        assert ep is not None
        c = self.config
        plan: DrawingPlan = ep["plan"]
        a = ep["assessment"]
        h, w = plan.image_shape
        status = self.node_status()
        by_id = {j.id: j for j in plan.junctions}
        rows = []
        for slot in ep["slots"]:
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
        conn = a.junction_connected
        cov = a.end_covered
        width_ratio = a.width_px / a.target_width_px if a.target_width_px > 0 else 0.0
        hist = ep.get("history") or []
        prev = hist[-2] if len(hist) >= 2 else (plan.z_offset_mm, width_ratio)
        glob = np.array([
            _squash(a.thickness_ratio), float(a.too_thin), float(a.too_thick), a.iou, a.f1,
            (plan.z_offset_mm - c.z_min_mm) / (c.z_max_mm - c.z_min_mm),
            min(1.0, ep["executions"] / c.max_iterations),
            min(1.0, width_ratio / 2.0),
            float(np.mean(list(conn.values()))) if conn else 1.0,
            float(np.mean(list(cov.values()))) if cov else 1.0,
            _squash(c.thickness_threshold),
            a.target_width_px / plan.px_per_mm / TARGET_WIDTH_SCALE_MM,
            # the execution before this one (this one's own values after the first): how
            # the width answered the last change of depth — the brush's slope (Fig 4.14)
            (prev[0] - c.z_min_mm) / (c.z_max_mm - c.z_min_mm),
            min(1.0, prev[1] / 2.0),
        ], np.float32)
        return {"overlap": self._overlap_channels(), "nodes": nodes,
                "globals": np.clip(glob, 0.0, 1.0).astype(np.float32)}

    def _node_disc_image(self, shape: tuple[int, int]) -> np.ndarray:
        ep = self._episode
        assert ep is not None
        img = np.zeros(shape, np.uint8)
        status = self.node_status()
        for j in ep["plan"].junctions:
            r = max(2, round(j.radius * (1.0 if j.kind == "junction" else 1.5)))
            cv2.circle(img, (round(j.xy[0]), round(j.xy[1])), r, 96 if status[j.id][0] else 255, -1)
        return img

    def _overlap_channels(self) -> np.ndarray:
        ep = self._episode
        assert ep is not None
        s = self.config.obs_size
        target = ep["drawing"].ink.astype(np.uint8) * 255
        executed = ep["rectified"].astype(np.uint8) * 255
        discs = self._node_disc_image(target.shape)
        chans = [cv2.resize(x, (s, s), interpolation=cv2.INTER_AREA) for x in (target, executed, discs)]
        return np.stack(chans, 0).astype(np.uint8)

    def overlap_picture(self) -> np.ndarray:
        """RGB uint8 overlap at full resolution (like thesis Fig 4.8 / 5.7): target in
        light red, execution in blue, both in dark purple; junction circles green when
        connected, red when not; free-end circles orange when uncovered."""
        ep = self._episode
        assert ep is not None
        t = ep["drawing"].ink
        e = ep["rectified"]
        img = np.full((*t.shape, 3), 255, np.uint8)
        img[t & ~e] = (240, 150, 150)
        img[e & ~t] = (60, 110, 230)
        img[t & e] = (70, 30, 90)
        status = self.node_status()
        for j in ep["plan"].junctions:
            ok = status[j.id][0]
            if j.kind == "junction":
                colour = (0, 170, 0) if ok else (230, 0, 0)
            elif ok:
                continue
            else:
                colour = (255, 140, 0)
            cv2.circle(img, (round(j.xy[0]), round(j.xy[1])), max(3, round(j.radius) + 2), colour, 1,
                       cv2.LINE_AA)
        return img

    def _info(self, execution: Execution) -> dict[str, Any]:
        ep = self._episode
        assert ep is not None
        a = ep["assessment"]
        plan: DrawingPlan = ep["plan"]
        n_nodes = len(plan.junctions)
        info = {
            "executions": ep["executions"],
            "z_mm": plan.z_offset_mm,
            "accepted": bool(a.accepted),
            "iou": float(a.iou),
            "f1": float(a.f1),
            "thickness_ratio": float(a.thickness_ratio),
            "junctions_connected": int(sum(a.junction_connected.values())),
            "junctions_total": len(a.junction_connected),
            "ends_covered": int(sum(a.end_covered.values())),
            "ends_total": len(a.end_covered),
            # executed ink outside the original, as a fraction of the original's ink: what
            # elongating too far (or pressing too deep) costs
            "ink_outside": float(a.O_r) / max(float(np.count_nonzero(ep["drawing"].ink)), 1.0),
            "nodes": n_nodes,
            "nodes_merged": n_nodes - len(ep["slots"]),
            "assessment": a.to_dict(),
        }
        if ep["rectification"] is not None and ep["executions"] == 1:
            info["rectification"] = ep["rectification"].to_dict()
        if ep["rectification"] is not None and not ep["rectification"].converged:
            # the episode's H could not be trusted: every assessment of it is suspect
            info["rectification_untrusted"] = str(getattr(ep["rectification"], "message", ""))
        if ep.get("calibration") is not None and ep["executions"] == 1:
            info["calibration"] = ep["calibration"]
        # what elongation cannot fix: an open junction where no stroke ends (a crossing)
        unfixable = []
        for j in plan.junctions:
            if j.kind != "junction" or a.junction_connected.get(j.id, True):
                continue
            if not j.ends:
                unfixable.append({"node": j.id, "why": "open junction with no stroke end to elongate"})
            elif all(plan.elongation_px.get(e, 0.0) >= self.config.max_elongation_px - 1e-6
                     for e in j.ends):
                unfixable.append({"node": j.id, "why": "still open at the elongation limit "
                                  f"({self.config.max_elongation_px:g} px): elongating along "
                                  "the end's tangent does not reach the other strokes"})
        if unfixable:
            info["unfixable"] = unfixable
        if execution.aborted:
            info["aborted"] = execution.reason
        return info

    # --- state for run logs / resume -------------------------------------------------------
    @property
    def plan(self) -> DrawingPlan:
        assert self._episode is not None, "call reset() first"
        return self._episode["plan"]

    @property
    def assessment(self) -> Any:
        assert self._episode is not None, "call reset() first"
        return self._episode["assessment"]

    @property
    def last_execution(self) -> Execution:
        assert self._episode is not None, "call reset() first"
        return self._episode["last_execution"]

    @property
    def slots(self) -> list[list[int]]:
        assert self._episode is not None, "call reset() first"
        return self._episode["slots"]
