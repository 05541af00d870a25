"""The faithful task: stroke-level corrections in the plan, per-stroke measures, the faithful
acceptance, the tolerant F1, DrawFaithful-v0's spaces and the ILC corrector."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from planners.types import Drawing, DrawingPlan, Junction, Stroke, path_normals, station_coordinate
from robodraw_env.executor import Execution
from robodraw_env.vision.assess import AssessConfig, assess, branch_points, tolerant_f1
from robodraw_env.vision.strokes import measure_strokes

PPM = 1.0 / 0.3


def _line_plan(shape=(120, 200), y: float = 60.0, x0: float = 30.0, x1: float = 170.0,
               free_ends: bool = True) -> DrawingPlan:
    pts = np.stack([np.arange(x0, x1 + 0.5, 1.0), np.full(int(x1 - x0) + 1, y)], 1)
    s = Stroke(0, pts, start_node=0 if free_ends else None, end_node=1 if free_ends else None)
    js = [Junction(0, pts[0], 3.0, "free_end", [(0, "start")]),
          Junction(1, pts[-1], 3.0, "free_end", [(0, "end")])] if free_ends else []
    return DrawingPlan(image_shape=shape, px_per_mm=PPM, strokes=[s], junctions=js)


def _draw(shape, polylines, width: int) -> np.ndarray:
    img = np.zeros(shape, np.uint8)
    for p in polylines:
        cv2.polylines(img, [np.round(p).astype(np.int32)], False, 255, width, cv2.LINE_8)
    return img > 0


# --- the plan -------------------------------------------------------------------------------

def test_lateral_offset_moves_the_path_along_its_left_normal_and_round_trips():
    plan = _line_plan()
    st = plan.strokes[0]
    st.lateral_mm = np.full(6, 0.6)  # 2 px along (−t_y, t_x) = +y (down the page) for +x
    st.dz_mm = -0.4
    plan.z_offset_mm = -1.0
    tr = plan.trajectories()[0]
    np.testing.assert_allclose(tr.points[:, 1], 60.0 + 0.6 * PPM, atol=1e-6)
    np.testing.assert_allclose(tr.z_mm, -1.4)
    back = DrawingPlan.from_dict(plan.to_dict())
    np.testing.assert_allclose(back.strokes[0].lateral_mm, st.lateral_mm)
    assert back.strokes[0].dz_mm == pytest.approx(-0.4)
    # drawn the other way, the same offset is the same place on the sheet
    rev = st.reversed()
    plan2 = DrawingPlan(plan.image_shape, PPM, [rev], z_offset_mm=-1.0)
    np.testing.assert_allclose(plan2.trajectories()[0].points[::-1], tr.points, atol=1e-6)


def test_a_profile_bends_the_path_smoothly_between_stations():
    plan = _line_plan()
    plan.strokes[0].lateral_mm = np.array([0.0, 0.0, 0.9, 0.0, 0.0, 0.0])
    y = plan.trajectories()[0].points[:, 1]
    d = y - 60.0
    assert d.max() == pytest.approx(0.9 * PPM, rel=1e-3) and d.min() >= -1e-9
    assert np.abs(np.diff(d)).max() < 0.2 * d.max()  # no kink


def test_bends_get_stations_of_their_own():
    # an L: 100 px straight, a right-angle turn, 100 px straight
    pts = np.vstack([np.stack([np.arange(0, 100), np.zeros(100)], 1),
                     np.stack([np.full(100, 100.0), np.arange(0, 100)], 1)])
    u = station_coordinate(pts)
    k = np.argmin(np.abs(np.arange(len(pts)) - 100))
    # the turn takes more of the coordinate than its few pixels of arc
    assert u[k + 4] - u[k - 4] > 0.1
    assert u[0] == 0.0 and u[-1] == pytest.approx(1.0)
    n = path_normals(pts[:50])
    np.testing.assert_allclose(n[10], [0.0, 1.0], atol=1e-9)


# --- the measures ---------------------------------------------------------------------------

def test_a_shifted_thinner_stroke_is_measured_as_shifted_and_thin():
    plan = _line_plan()
    st = plan.strokes[0]
    target = _draw(plan.image_shape, [st.points], 9)
    shifted = st.points - [0.0, 2.0]  # 2 px up the page: against the normal (0, 1)
    executed = _draw(plan.image_shape, [shifted], 5)
    m, ends = measure_strokes(target, executed, plan, 9.0)
    ms = m[0]
    assert ms.measured and ms.coverage == 1.0
    np.testing.assert_allclose(ms.lateral_px, -2.0, atol=0.5)
    rows = executed[:, 100].sum() / target[:, 100].sum()  # (cv2 draws w + 2 rows)
    assert ms.width_ratio == pytest.approx(rows, abs=0.05) and ms.width_ratio < 0.7
    assert ms.deviation_p95_px == pytest.approx(2.0, abs=0.5)
    assert set(ends) == {(0, "start"), (0, "end")}


def test_end_errors_say_short_of_the_tip_or_past_it():
    plan = _line_plan()
    st = plan.strokes[0]
    target = _draw(plan.image_shape, [st.points], 7)
    short = _draw(plan.image_shape, [st.points[10:]], 7)  # starts 10 px late
    over = _draw(plan.image_shape, [np.vstack([st.points, [[182.0, 60.0]]])], 7)  # 12 px past
    _, e1 = measure_strokes(target, short, plan, 7.0)
    _, e2 = measure_strokes(target, over, plan, 7.0)
    assert e1[(0, "start")].short_px == pytest.approx(10.0, abs=1.0)
    assert e1[(0, "start")].over_px == 0.0 and e1[(0, "end")].short_px <= 0.5
    assert e2[(0, "end")].over_px == pytest.approx(12.0, abs=1.0)
    assert e2[(0, "end")].signed_px > 0 > e1[(0, "start")].signed_px


def test_tolerant_f1_forgives_one_pixel_that_the_strict_one_does_not():
    plan = _line_plan()
    t = _draw(plan.image_shape, [plan.strokes[0].points], 5)
    e = np.roll(t, 1, axis=0)
    strict = assess(t, e, plan).f1
    assert strict < 0.9  # 7 rows shifted by one: 6 of 7 overlap
    assert tolerant_f1(t, e, 1.0) == pytest.approx(1.0)
    assert tolerant_f1(t, e, 0.0) == pytest.approx(strict)


def test_a_thick_cross_whose_skeleton_meets_in_a_block_is_a_branch():
    img = np.zeros((40, 40), bool)
    img[19:21, 5:35] = True
    img[5:35, 19:21] = True
    skel = np.zeros_like(img)
    skel[19:21, 5:35] = False
    skel[19, 5:19] = skel[20, 21:35] = True
    skel[5:19, 20] = skel[21:35, 19] = True
    skel[19:21, 19:21] = True  # the 2 x 2 block where the four arms meet
    bp = branch_points(skel)
    assert bp[19:21, 19:21].any()
    line = np.zeros_like(img)
    line[20, 5:35] = True
    assert not branch_points(line).any()


def test_faithful_acceptance_refuses_what_the_thesis_accepts():
    plan = _line_plan()
    st = plan.strokes[0]
    target = _draw(plan.image_shape, [st.points], 7)
    # the thesis's criterion: thick enough (O_r/R_o >= 0.3), no junction open — but the
    # stroke is drawn 3 px (0.9 mm) off its centreline and stops 6 px (1.8 mm) short
    executed = _draw(plan.image_shape, [st.points[6:] - [0.0, 3.0]], 7)
    thesis = assess(target, executed, plan, AssessConfig())
    faithful = assess(target, executed, plan, AssessConfig(acceptance="faithful"))
    assert thesis.accepted, thesis.reasons
    assert not faithful.accepted
    why = " ".join(faithful.reasons)
    assert "short by more than 1 mm" in why and "off their centreline" in why
    # the same stroke on its centreline, full length and width: accepted by both
    good = assess(target, target.copy(), plan, AssessConfig(acceptance="faithful"))
    assert good.accepted and good.faithful, good.reasons


# --- the env --------------------------------------------------------------------------------

def _fast_faithful(**kw: Any):
    return gym.make("robodraw/DrawFaithful-v0", canvas_px=192, rectification="oracle",
                    render_camera=False, **kw)


def test_faithful_env_spaces_pass_both_checkers():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = _fast_faithful().unwrapped
    c = env.config
    assert env.action_space.shape == (1 + c.j_max + c.s_max * (1 + c.stations),)
    assert env.observation_space["strokes"].shape[0] == c.s_max
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)
        sb3_check(env, warn=True)
    obs, info = env.reset(seed=3)
    n = info["strokes_total"] - info["strokes_unslotted"]
    present = obs["strokes"][:, 0]
    assert present[:n].all() and not present[n:].any()
    assert not obs["strokes"][n:].any()  # padded rows are zeros
    env.close()


def test_the_other_env_ids_keep_their_spaces():
    env = gym.make("robodraw/Draw-v0").unwrapped
    assert env.action_space.shape == (1 + env.config.j_max,)
    assert "strokes" not in env.observation_space.spaces
    env.close()


@dataclass
class _Skewed:
    """The sim, but stroke ``sid`` comes out displaced by ``lateral_mm`` and ``dz_mm`` lighter:
    a robot whose path for that stroke is off (a loose pen holder, a mis-taught point)."""

    inner: Any
    sid: int
    lateral_mm: float = 0.0
    dz_mm: float = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        self.inner.reset(rng)

    def execute(self, plan: DrawingPlan, rng: np.random.Generator) -> Execution:
        p = plan.copy()
        st = p.stroke_by_id(self.sid)
        k = 8 if st.lateral_mm is None else len(st.lateral_mm)
        base = np.zeros(k) if st.lateral_mm is None else st.lateral_mm
        st.lateral_mm = base + self.lateral_mm
        st.dz_mm += self.dz_mm
        return self.inner.execute(p, rng)

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def _two_strokes() -> Drawing:
    img = np.zeros((192, 192), np.uint8)
    cv2.line(img, (30, 60), (160, 60), 255, 7)
    cv2.line(img, (30, 130), (160, 130), 255, 7)
    return Drawing(ink=img > 0, px_per_mm=PPM, source="two strokes")


def _skewed_env(**skew: float):
    from robodraw_env.sim.config import SimConfig, training_config
    from robodraw_env.sim.sim_executor import SimExecutor

    probe = _fast_faithful(randomize=False).unwrapped
    plan = probe.plan_for(_two_strokes())
    probe.close()
    sid = plan.strokes[0].id
    cfg = training_config(SimConfig())
    inner = SimExecutor(replace(cfg, randomize=replace(cfg.randomize, enabled=False)))
    env = _fast_faithful(randomize=False, executor=_Skewed(inner, sid, **skew),
                         z_initial_mm=-1.5)
    return env, sid


def test_ilc_pulls_a_stroke_offset_by_2_mm_back_within_half_a_mm_in_four_executions():
    from agents.policy import make_policy

    env, sid = _skewed_env(lateral_mm=2.0)
    pol = make_policy("ilc", env)
    pol.reset()
    obs, info = env.reset(seed=0, options={"drawing": _two_strokes()})
    a = env.unwrapped.assessment
    first = float(np.nanmax(np.abs(a.strokes[sid].lateral_px))) / PPM
    assert first > 1.5  # the displacement is seen
    dev = []
    for _ in range(3):  # executions 2, 3, 4
        obs, _, term, trunc, info = env.step(pol.predict(obs))
        m = env.unwrapped.assessment.strokes[sid]
        dev.append(m.deviation_p95_px / PPM)
    assert dev[-1] <= 0.5, dev
    plan = env.unwrapped.plan
    # the correction is in the plan, in mm, opposite to the displacement
    assert np.all(plan.stroke_by_id(sid).lateral_mm < -1.0), plan.stroke_by_id(sid).lateral_mm
    env.close()


def test_ilc_presses_only_the_thin_stroke_deeper():
    from agents.policy import make_policy

    env, sid = _skewed_env(dz_mm=1.0)  # that stroke comes out 1 mm lighter (thinner) than the other
    pol = make_policy("ilc", env)
    pol.reset()
    obs, _ = env.reset(seed=0, options={"drawing": _two_strokes()})
    a = env.unwrapped.assessment
    other_id = next(s.id for s in env.unwrapped.plan.strokes if s.id != sid)
    assert a.strokes[sid].width_ratio < a.strokes[other_id].width_ratio - 0.05
    for _ in range(3):
        obs, *_ = env.step(pol.predict(obs))
    plan = env.unwrapped.plan
    thin, other = plan.stroke_by_id(sid).dz_mm, plan.stroke_by_id(other_id).dz_mm
    assert thin < 0.0 < other and other - thin > 0.5, (thin, other)
    env.close()


def test_ilc_on_the_thesis_task_uses_only_depth_and_elongation():
    from agents.policy import make_policy

    env = gym.make("robodraw/DrawTrain-v0")
    pol = make_policy("ilc", env)
    pol.reset()
    obs, _ = env.reset(seed=1)
    act = pol.predict(obs)
    assert act.shape == env.action_space.shape
    assert act[0] < 0  # the first execution is thin: deeper
    env.close()


def test_an_end_is_trimmed_only_where_the_task_allows_it():
    plan = _line_plan()
    plan.elongate(0, "end", -10.0)  # the thesis: never shorter than planned
    assert plan.trajectories()[0].points[-1, 0] == pytest.approx(170.0)
    plan.elongate(0, "end", -10.0, floor_px=-10.0)
    tr = plan.trajectories()[0]
    assert tr.points[-1, 0] == pytest.approx(160.0) and tr.points[0, 0] == pytest.approx(30.0)
    plan.elongate(0, "start", -500.0, floor_px=-500.0)  # never trimmed away
    assert len(plan.trajectories()[0].points) >= 2


def test_the_demo_execution_the_thesis_accepts_is_refused_by_the_faithful_criterion():
    """The rule on the bundled pavilion (``robodraw demo``): the execution the thesis's criterion
    accepts still has strokes drawn beside or thinner than their targets."""
    from agents.policy import make_policy
    from robodraw_env.corpus import bundled_drawing_path, load_image_drawing

    env = gym.make("robodraw/Draw-v0")
    pol = make_policy("rule", env)
    pol.reset()
    obs, info = env.reset(seed=0, options={"drawing": load_image_drawing(
        bundled_drawing_path("pavilion"))})
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol.predict(obs))
    assert term and info["accepted"], info["reason"]
    assert info["faithful"] is False and info["faithful_reasons"]
    u = env.unwrapped
    again = assess(u.episode.drawing.ink, u.episode.rectified, u.plan,
                   AssessConfig(acceptance="faithful"))
    assert not again.accepted and again.reasons == info["faithful_reasons"]
    env.close()


def test_ink_of_a_stroke_beyond_the_tip_is_not_overshoot():
    plan = _line_plan()
    st = plan.strokes[0]
    other = np.array([[195.0, 20.0], [195.0, 100.0]])  # a vertical stroke 16 px past the tip
    target = _draw(plan.image_shape, [st.points, other], 7)
    _, e = measure_strokes(target, target.copy(), plan, 7.0)
    assert e[(0, "end")].over_px <= 1.0
    # the execution runs on into the other stroke: what it overshoots is bounded by it
    bridge = _draw(plan.image_shape, [np.vstack([st.points, [[195.0, 60.0]]]), other], 7)
    _, e3 = measure_strokes(target, bridge, plan, 7.0)
    assert e3[(0, "end")].over_px < 12.0
    over = _draw(plan.image_shape, [np.vstack([st.points, [[176.0, 60.0]]]), other], 7)
    _, e2 = measure_strokes(target, over, plan, 7.0)
    assert e2[(0, "end")].over_px == pytest.approx(6.0, abs=1.5)
