"""The iterative drawing loop as a Gymnasium environment (thesis Fig 5.4).

The episode's state lives in :mod:`robodraw_env.episode`, what the task asks of an execution
in :mod:`robodraw_env.task` and the observation in :mod:`robodraw_env.observation`; this
module runs the loop: plan, execute, rectify, assess, observe.
"""

from __future__ import annotations

import hashlib
import json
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
from robodraw_core.lru import LRU
from robodraw_env.corpus import Corpus, load_image_drawing, make_corpus
from robodraw_env.env_config import EnvConfig
from robodraw_env.episode import Episode
from robodraw_env.executor import Execution, Executor, calibration_rectification
from robodraw_env.observation import (
    GLOBAL_FEATURES,
    NODE_FEATURES,
    TARGET_WIDTH_SCALE_MM,
    OverlapObservation,
)
from robodraw_env.task import DrawingTask, NodeStatus, width_ratio

__all__ = ["GLOBAL_FEATURES", "NODE_FEATURES", "TARGET_WIDTH_SCALE_MM", "RoboDrawEnv"]

_PLAN_CACHE_SIZE = 64


class RoboDrawEnv(gym.Env):
    """Iterative, vision-corrected robot drawing of a line drawing.

    One step is one full execution of the drawing on a fresh sheet: the correction in the
    action is applied to the drawing plan, the executor (simulated brush or real robot)
    draws it, the camera image is rectified into the target's frame and assessed.

    ## Action Space
    ``Box(-1, 1, (1 + j_max,), float32)``. Element 0 is Δz (scaled by ``dz_max_mm``;
    negative presses deeper). Elements 1.. are Δl per node slot (scaled by ``dl_max_px``):
    every stroke end at the slot's node(s) is elongated along its outward Bezier tangent
    (thesis §5.2B); negative values shorten, never below the planned length (less
    ``max_shortening_px``, 0 on the thesis's task: the faithful task may trim an end the
    brush carries past its tip). Slots beyond the
    plan's nodes are ignored.

    With ``action="strokes"`` (``DrawFaithful-v0``) ``s_max × (1 + stations)`` more elements
    follow: per stroke slot, a Δz of that stroke's own depth (scaled by
    ``dz_stroke_max_mm``, on top of the global z) and a change of its lateral offset at the K
    stations (scaled by ``lateral_max_mm``; a smooth displacement of the path normal to it).
    Both accumulate in the plan (mm), within ``dz_stroke_range_mm`` and ``lateral_range_mm``,
    so they reach G-code and the robot unchanged.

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
    - ``strokes`` (``action="strokes"`` only): float32 ``(s_max, 13 + 2K)``, one row per
      stroke slot: present, measured, length / image diagonal, coverage, executed/target
      width / 2, target width / 5 mm, own Δz, p95 centreline deviation / (2 lateral_max),
      start and end error (0.5 ± mm / 10: past the tip positive), the node slots at its two
      ends ((slot + 1) / (j_max + 1), 0: none), mm per image px, the measured signed lateral
      deviation at each station (0.5 ± mm / (2 lateral_max)) and the offset applied there
      (0.5 ± mm / (2 lateral_range)). Column names: ``observation.stroke_features(K)``.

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
    With ``acceptance="faithful"`` it is accepted only when it looks like the target, judged
    per stroke and end (``config.faithful``): every junction connected, every free end
    reached within 1 mm and not overshot by more, every stroke inked along its length, its
    median width within ±15 % (or one camera pixel) of the target's, its centreline within
    0.5 mm (95th percentile, or a quarter of the width).
    Otherwise (the thesis's task) terminated when accepted: O_r/R_o inside [``thickness_threshold``,
    ``thickness_upper``], every junction connected, every end covered (if required) and
    IoU ≥ ``min_iou`` (docs/thesis-errata.md §2: no winning by smearing ink). Truncated at
    ``max_iterations`` executions, or when the executor aborts (e-stop, safety refusal,
    lost connection); ``info["reason"]`` says which.

    ## Arguments
    ``config`` (:class:`EnvConfig`), ``config_path`` (YAML), ``executor`` (default: the
    simulator), ``drawings`` (a :class:`Corpus`, overriding ``config.corpus``),
    ``render_mode`` (``"rgb_array"``), and any ``EnvConfig`` field as a keyword override.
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
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, "
                             f"got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.corpus = drawings if drawings is not None else make_corpus(
            config.corpus, config.canvas_px, config.line_width_px, config.line_width_px_max,
            config.split)
        self._executor = executor
        self.task = DrawingTask(config)
        self.observation_type = OverlapObservation(config)
        n_act = 1 + config.j_max
        if config.action == "strokes":
            n_act += config.s_max * (1 + config.stations)
        self.action_space = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        self.observation_space = self.observation_type.space()
        self._plans: LRU[DrawingPlan] = LRU(_PLAN_CACHE_SIZE)
        self._episode: Episode | None = None
        self._twin_corrector: Any = None
        self._twin_executor: Executor | None = None
        self._rehearsal: Any = None  # robodraw_env.rehearsal.Rehearsal of this episode
        self._twin_refused = ""

    # --- construction helpers ----------------------------------------------------------
    @property
    def executor(self) -> Executor:
        """The backend; the simulator (configured from ``config``) unless one was given."""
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

    @property
    def episode(self) -> Episode:
        """The running episode; every accessor of episode state goes through here."""
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode

    def _drawing_from_option(self, value: Any) -> Drawing:
        if isinstance(value, Drawing):
            return value
        if isinstance(value, (str, Path)):
            return load_image_drawing(value)
        arr = np.asarray(value)
        if arr.ndim != 2 or arr.size == 0:
            raise InputError("options['drawing']: expected a 2-D image array, "
                             f"got shape {arr.shape}")
        ink = arr if arr.dtype == bool else arr < 128
        return Drawing(ink=ink, source="array")

    def plan_for(self, drawing: Drawing) -> DrawingPlan:
        """The preliminary scheme for ``drawing`` (cached: planning is deterministic)."""
        key = hashlib.sha1(np.packbits(drawing.ink).tobytes() + str(drawing.shape).encode()
                           + str(drawing.px_per_mm).encode()).hexdigest()

        def make() -> DrawingPlan:
            from planners import plan_drawing
            from robodraw_env.corners import split_hairpins

            return split_hairpins(plan_drawing(drawing, order="best", allow_reverse=True,
                                               rng=np.random.default_rng(0)))

        return self._plans.get_or_make(key, make).copy()

    # --- gym API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        given = options.get("drawing")
        drawing = (self._drawing_from_option(given) if given is not None
                   else self.corpus.sample(self.np_random))
        if isinstance(options.get("plan"), DrawingPlan):  # a rehearsal starts from a given plan
            plan = options["plan"].copy()
        else:
            plan = self.plan_for(drawing)
            plan.z_offset_mm = float(self.config.z_initial_mm)
        slots = node_slots(plan, self.config.j_max, self.config.node_overflow)
        self.executor.reset(self.np_random)
        self._rehearsal = None
        twin = self._episode_twin(resume=options.get("resume") is not None) \
            if self.config.precompensate > 0 else None
        calibration = None
        if self.config.z_start == "calibrated" and "plan" not in options:
            # with a twin, its calibration sheet is drawn on the twin: no real sheet spent
            calibration = self._calibrate_start(drawing, twin)
            plan.z_offset_mm = calibration["z_start_mm"]
        self._episode = Episode(drawing=drawing, plan=plan, slots=slots, calibration=calibration,
                                stroke_slots=self._stroke_slots(plan))
        if options.get("resume") is not None:
            if twin is not None:  # later rehearsals go on; what the twin learned is lost
                self._start_rehearsal(twin, rehearse=False)
            return self._resume(options["resume"])
        if twin is not None:
            self._start_rehearsal(twin)
        execution = self._execute()
        obs = self.observation_type.observe(self._episode)
        info = self._info(execution)
        self._episode.quality = self.task.quality(self._episode.assessment)
        # the first execution may already end the episode (accepted, aborted, a budget of 1):
        # reset cannot return terminated/truncated, so its info says so
        terminated, truncated, reason = self.task.end(self._episode.assessment, execution,
                                                      self._episode.executions)
        info["terminated"], info["truncated"] = terminated, truncated
        if reason:
            info["reason"] = reason
        return obs, info

    def _stroke_slots(self, plan: DrawingPlan) -> list[int]:
        """The strokes that stroke-level corrections reach: the first ``s_max`` in execution
        order (``node_overflow="error"`` refuses a drawing with more; otherwise the rest keep
        only the global and junction corrections, and ``info`` says how many)."""
        c = self.config
        if c.action != "strokes":
            return []
        if len(plan.strokes) > c.s_max and c.node_overflow == "error":
            raise InputError(f"drawing has {len(plan.strokes)} strokes, more than the "
                             f"{c.s_max} stroke slots (s_max)")
        return [s.id for s in plan.strokes[: c.s_max]]

    def _calibrate_start(self, drawing: Drawing, executor: Executor | None = None
                         ) -> dict[str, Any]:
        """The preliminary depth from the brush's calibration curve (thesis Fig 4.14): draw the
        calibration sheet once with this episode's brush, measure width vs z, and start at the
        z whose width matches the target's measured line width."""
        from robodraw_env.sim.calibration import CalibrationLayout, calibrate
        from robodraw_env.vision.assess import _target_info

        c = self.config
        lay = CalibrationLayout(z_mm=tuple(np.round(np.linspace(0.0, c.z_min_mm, 8), 3)),
                                length_mm=30.0)
        crng = np.random.default_rng(self.np_random.integers(2**63))
        ex = executor if executor is not None else self.executor
        cal = calibrate(ex, crng, lay, method=calibration_rectification(ex), reset=False)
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
        parameters are drawn again from the same seed, then the plan, the counters, the
        (z, width ratio) history the observation reads and the random generator's state are
        restored.
        """
        ep = self.episode
        return {
            "plan": ep.plan.to_dict(exact=True),
            "executions": ep.executions,
            "quality": ep.quality,
            "rng_state": self.np_random.bit_generator.state,
            "H": None if ep.H is None else np.asarray(ep.H).tolist(),
            "history": [[float(z), float(r)] for z, r in ep.history],
        }

    def _resume(self, state: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        ep = self.episode
        try:
            ep.plan = DrawingPlan.from_dict(state["plan"], source="resume state")
            ep.executions = int(state["executions"])
            ep.quality = float(state["quality"])
            ep.H = None if state.get("H") is None else np.asarray(state["H"], float)
            # without it the execution before is unknown: the observation repeats this one's
            ep.history = [(float(z), float(r)) for z, r in state.get("history") or []]
            rectified = np.asarray(state["rectified"]).astype(bool)
            self.np_random.bit_generator.state = state["rng_state"]
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError("cannot resume: malformed state "
                             f"({type(exc).__name__}: {exc})") from None
        if rectified.shape != ep.drawing.shape:
            raise InputError(f"cannot resume: rectified image is {rectified.shape}, "
                             f"the drawing is {ep.drawing.shape}")
        ep.rectified = rectified
        ep.assessment = self.task.assess(ep.drawing.ink, rectified, ep.plan)
        empty = Execution(captured=rectified.astype(np.uint8) * 255,
                          layout=None)  # type: ignore[arg-type]
        ep.last_execution = empty
        return self.observation_type.observe(ep), self._info(empty)

    def step(self, action: np.ndarray
             ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("action contains NaN or inf")
        a = np.clip(a, -1.0, 1.0)
        c = self.config
        self.apply_correction(float(a[0]) * c.dz_max_mm, a[1:1 + c.j_max] * c.dl_max_px)
        if c.action == "strokes":
            tail = a[1 + c.j_max:].reshape(c.s_max, 1 + c.stations)
            self.apply_stroke_correction(tail[:, 0] * c.dz_stroke_max_mm,
                                         tail[:, 1:] * c.lateral_max_mm)
        if self._rehearsal is not None and c.rehearse == "every":
            ep = self.episode
            ep.plan = self._rehearsal.rehearse(ep.drawing, ep.plan, ep.executions + 1).plan
        execution = self._execute()
        ep = self.episode
        quality = self.task.quality(ep.assessment)
        terminated, truncated, reason = self.task.end(ep.assessment, execution, ep.executions)
        reward = self.task.reward(quality, ep.quality, terminated)
        ep.quality = quality
        info = self._info(execution)
        if reason:
            info["reason"] = reason
        return self.observation_type.observe(ep), float(reward), terminated, truncated, info

    def apply_correction(self, dz_mm: float, dl_px: np.ndarray) -> None:
        """Apply Δz (mm) and Δl per slot (px) to the episode's plan, within the configured
        bounds."""
        ep = self.episode
        plan = ep.plan
        c = self.config
        plan.z_offset_mm = float(np.clip(plan.z_offset_mm + dz_mm, c.z_min_mm, c.z_max_mm))
        for slot, dl in zip(ep.slots, np.asarray(dl_px, float)):
            if dl == 0.0:
                continue
            for jid in slot:
                for sid, which in plan.junction_by_id(jid).ends:
                    plan.elongate(sid, which, dl, floor_px=-c.max_shortening_px)
                    key = (sid, which)
                    plan.elongation_px[key] = min(plan.elongation_px[key], c.max_elongation_px)

    def apply_stroke_correction(self, dz_mm: np.ndarray, lateral_mm: np.ndarray) -> None:
        """Add Δz (mm) and a lateral offset change at the K stations (mm) to each slotted
        stroke, within ``dz_stroke_range_mm`` / ``lateral_range_mm`` and keeping every
        stroke's depth (global + own) inside [z_min, z_max]."""
        ep = self.episode
        plan = ep.plan
        c = self.config
        dz_mm = np.asarray(dz_mm, float).reshape(-1)
        lateral_mm = np.asarray(lateral_mm, float).reshape(len(dz_mm), -1)
        for sid, dz, du in zip(ep.stroke_slots, dz_mm, lateral_mm):
            st = plan.stroke_by_id(sid)
            st.dz_mm = float(np.clip(st.dz_mm + dz, -c.dz_stroke_range_mm, c.dz_stroke_range_mm))
            if np.any(du) or st.lateral_mm is not None:
                cur = np.zeros(c.stations) if st.lateral_mm is None else st.lateral_mm
                st.lateral_mm = np.clip(cur + du, -c.lateral_range_mm, c.lateral_range_mm)
        for st in plan.strokes:  # the global z may have moved: no stroke leaves the z range
            st.dz_mm = float(np.clip(st.dz_mm, c.z_min_mm - plan.z_offset_mm,
                                     c.z_max_mm - plan.z_offset_mm))

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array" or self._episode is None:
            return None
        return self.overlap_picture()

    def close(self) -> None:
        if self._executor is not None:
            self._executor.close()

    # --- internals -----------------------------------------------------------------------
    def _execute(self) -> Execution:
        """Run the plan once and assess the result (an aborted run keeps the last assessment)."""
        ep = self.episode
        execution = self.executor.execute(ep.plan, self.np_random)
        ep.executions += 1
        ep.last_execution = execution
        target: np.ndarray = ep.drawing.ink
        if execution.aborted:
            # an aborted execution's picture is not a drawing to learn from or to rectify
            # (no H is cached from it): keep the last assessment, or an empty sheet's
            if ep.assessment is None:
                ep.rectified = np.zeros_like(target, dtype=bool)
                ep.assessment = self.task.assess(target, ep.rectified, ep.plan)
            return execution
        executed = self._rectified_ink(execution, target)
        ep.rectified = executed
        ep.assessment = self.task.assess(target, executed, ep.plan)
        ep.history.append((ep.plan.z_offset_mm, width_ratio(ep.assessment)))
        if self._rehearsal is not None:  # each real capture is evidence about the brush
            self._rehearsal.learn(ep.assessment, ep.plan)
        return execution

    # --- the brush twin --------------------------------------------------------------------
    def set_twin(self, corrector: Any, executor: Executor | None = None) -> None:
        """The corrector that rehearses on the brush twin (``precompensate``), and optionally
        the twin itself (otherwise built per episode as ``config.twin`` says). The corrector
        needs ``reset()`` and ``predict(obs)``; use its own instance, not the real loop's."""
        if not (callable(getattr(corrector, "predict", None))
                and callable(getattr(corrector, "reset", None))):
            raise InputError("set_twin: the corrector needs reset() and predict(obs), got "
                             f"{type(corrector).__name__}")
        self._twin_corrector = corrector
        self._twin_executor = executor

    def _episode_twin(self, resume: bool = False) -> Executor | None:
        """This episode's twin: the one given to :meth:`set_twin`, or built as ``config.twin``
        says; None when it cannot be had (a refused calibration sheet: the plain loop runs,
        and ``info["twin_refused"]`` says why; a resumed run draws no new sheet)."""
        c = self.config
        if resume and self._twin_executor is None and self._twin_kind() == "fit":
            return None
        if self._twin_corrector is None:
            raise InputError(f"precompensate: {c.precompensate} needs a corrector to rehearse "
                             "with: env.unwrapped.set_twin(policy) (agents.policy.make_policy "
                             "does it for the policy it makes)")
        self._twin_refused = ""
        if self._twin_executor is not None:
            twin = self._twin_executor
        else:
            twin, self._twin_refused = self._build_twin()
        if twin is not None:
            twin.reset(self.np_random)
        return twin

    def _start_rehearsal(self, twin: Executor, rehearse: bool = True) -> None:
        """Rehearse the preliminary plan on the twin; the real loop starts from its plan."""
        from robodraw_env.rehearsal import Rehearsal

        c = self.config
        ep = self.episode
        self._rehearsal = Rehearsal(c, twin, self._twin_corrector, c.precompensate,
                                    lambda cfg, ex: RoboDrawEnv(cfg, executor=ex), self._plans)
        if rehearse:
            ep.plan = self._rehearsal.rehearse(ep.drawing, ep.plan, 1).plan

    def _twin_kind(self) -> str:
        """``config.twin`` with ``auto`` resolved: the executor's own fitted brush (a robot
        profile's ``twin_brush``) when it has one, else a fit per episode."""
        kind = self.config.twin
        if kind == "auto":
            own = str(getattr(self.executor, "twin_brush", "") or "")
            return own or "fit"
        return kind

    def _side_rng(self, tag: str) -> np.random.Generator:
        """A generator derived from the episode's without advancing it: what the twin draws
        (its calibration sheet) leaves the real executions' randomness as it is without one."""
        state = json.dumps(self.np_random.bit_generator.state, sort_keys=True, default=str)
        digest = hashlib.sha256((state + tag).encode()).digest()
        return np.random.default_rng(int.from_bytes(digest[:8], "little"))

    def _build_twin(self) -> tuple[Executor | None, str]:
        """The twin ``config.twin`` names, or None and why not."""
        from robodraw_env.sim import twin as tw
        from robodraw_env.sim.config import SimConfig
        from robodraw_env.sim.sim_executor import SimExecutor

        kind = self._twin_kind()
        ex = self.executor
        sim_cfg = ex.config if isinstance(ex, SimExecutor) else \
            getattr(ex, "twin_sim_config", lambda: SimConfig())()
        if kind == "mean":
            return tw.make_twin("mean", config=sim_cfg), ""
        if kind == "true":
            if not isinstance(ex, SimExecutor) or ex.episode is None:
                raise InputError("twin: true needs the simulator as the executor (its brush "
                                 "is the twin's); use fit, mean or a brush YAML")
            return tw.make_twin("true", true=ex.episode.brush, config=sim_cfg), ""
        if kind == "fit":
            from robodraw_env.sim.tuft_fit import fit_on_executor

            crng = self._side_rng("twin-fit")
            # rectified from the sheet's marks even in the sim: the fit sees what a camera sees
            fit, reasons = fit_on_executor(ex, crng, "dlt", sim_cfg)
            if fit is None:
                return None, "; ".join(reasons)
            twin = tw.make_twin("fitted", fitted=fit.brush, config=sim_cfg)
            twin.fit = fit.to_dict()
            return twin, ""
        return tw.make_twin("fitted", fitted=tw.load_twin_brush(kind, sim_cfg.brush),
                            config=sim_cfg), ""

    def _rectified_ink(self, execution: Execution, target: np.ndarray) -> np.ndarray:
        """The execution's ink in the target's frame, by the configured rectification."""
        from robodraw_env.vision.binarize import ink_mask
        from robodraw_env.vision.rectify import rectify, warp_to_reference

        ep = self.episode
        mode = self.config.rectification
        if mode == "oracle" or not self.config.render_camera:
            if execution.ink is None:
                raise RuntimeError("oracle rectification needs an executor that reports "
                                   "ground-truth ink")
            return execution.ink > 0.5
        if mode == "oracle_h":
            if execution.H_true is None:
                raise RuntimeError("oracle_h rectification needs the executor's true homography")
            H = execution.H_true
        else:
            if ep.H is None:
                rect = rectify(execution.captured, target, layout=execution.layout, method="auto")
                ep.H, ep.rectification = rect.H, rect
            H = ep.H
        return ink_mask(warp_to_reference(execution.captured, H, target.shape))

    def node_status(self) -> NodeStatus:
        """Node id → (ok, gap px): junction connected / free end covered, and the largest gap."""
        return self.episode.node_status()

    def overlap_picture(self) -> np.ndarray:
        """RGB uint8 overlap at full resolution (like thesis Fig 4.8 / 5.7): target in
        light red, execution in blue, both in dark purple; junction circles green when
        connected, red when not; free-end circles orange when uncovered."""
        ep = self.episode
        t = ep.drawing.ink
        e = ep.rectified
        img = np.full((*t.shape, 3), 255, np.uint8)
        img[t & ~e] = (240, 150, 150)
        img[e & ~t] = (60, 110, 230)
        img[t & e] = (70, 30, 90)
        status = ep.node_status()
        for j in ep.plan.junctions:
            ok = status[j.id][0]
            if j.kind == "junction":
                colour = (0, 170, 0) if ok else (230, 0, 0)
            elif ok:
                continue
            else:
                colour = (255, 140, 0)
            cv2.circle(img, (round(j.xy[0]), round(j.xy[1])), max(3, round(j.radius) + 2),
                       colour, 1, cv2.LINE_AA)
        return img

    def _info(self, execution: Execution) -> dict[str, Any]:
        """The task's metrics plus what the episode adds: rectification, calibration, abort."""
        ep = self.episode
        a = ep.assessment
        info = self.task.metrics(ep.plan, a, ep.drawing.ink, len(ep.slots), ep.executions)
        if ep.rectification is not None and ep.executions == 1:
            info["rectification"] = ep.rectification.to_dict()
        if ep.rectification is not None and not ep.rectification.converged:
            # the episode's H could not be trusted: every assessment of it is suspect
            info["rectification_untrusted"] = str(getattr(ep.rectification, "message", ""))
        if ep.calibration is not None and ep.executions == 1:
            info["calibration"] = ep.calibration
        unfixable = self.task.unfixable(ep.plan, a)
        if unfixable:
            info["unfixable"] = unfixable
        if execution.aborted:
            info["aborted"] = execution.reason
        if self._rehearsal is not None:
            info["twin"] = self._rehearsal.summary()
            info["twin_executions"] = self._rehearsal.twin_executions
        elif self.config.precompensate > 0:
            info["twin_executions"] = 0
            if self._twin_refused:
                info["twin_refused"] = self._twin_refused
        if self.config.action == "strokes":
            info["strokes_total"] = len(ep.plan.strokes)
            info["strokes_unslotted"] = len(ep.plan.strokes) - len(ep.stroke_slots)
        return info

    # --- state for run logs / resume -------------------------------------------------------
    @property
    def plan(self) -> DrawingPlan:
        return self.episode.plan

    @property
    def assessment(self) -> Any:
        return self.episode.assessment

    @property
    def last_execution(self) -> Execution | None:
        return self.episode.last_execution

    @property
    def slots(self) -> list[list[int]]:
        return self.episode.slots
