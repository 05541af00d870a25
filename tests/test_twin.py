"""The brush twin: the tuft sheet, its fit, and pre-compensation in the env."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import cv2
import gymnasium as gym
import numpy as np
import pytest

import robodraw_env  # noqa: F401
from planners.types import Drawing
from robodraw_core.errors import ConfigError
from robodraw_env.sim import SimExecutor
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig, SimConfig
from robodraw_env.sim.tuft_fit import fit_tuft, measure_capture, predicted_curves
from robodraw_env.sim.tuft_sheet import TuftSheet, measure, sheet_plan
from robodraw_env.sim.twin import TwinExecutor, load_twin_brush, mean_brush

#: the "real" brush of the fit tests: none of the library's, leaning towards -x, wider,
#: with more friction than the default
KNOWN = replace(BrushConfig(), width_per_mm=1.15, width_tip_mm=0.4, friction_coeff=0.45,
                lean_mm_per_mm=0.3, lean_dir_rad=float(np.pi))


def _sheet_ink(brush: BrushParams) -> np.ndarray:
    tw = TwinExecutor(brush)
    tw.reset(np.random.default_rng(0))
    ex = tw.execute(sheet_plan(TuftSheet()), np.random.default_rng(0))
    assert ex.ink is not None
    return ex.ink / brush.ink_density


@pytest.fixture(scope="module")
def photo() -> SimpleNamespace:
    """The tuft sheet drawn by KNOWN on uneven paper and photographed at 30°."""
    cfg = SimConfig(brush=KNOWN)
    cfg = replace(cfg, randomize=replace(cfg.randomize, enabled=False))
    ex = SimExecutor(cfg)
    rng = np.random.default_rng(5)
    ex.reset(rng)
    e = ex.execute(sheet_plan(TuftSheet()), rng)
    return SimpleNamespace(captured=e.captured, layout=e.layout, brush=ex.episode.brush)


def test_the_sheet_shows_the_lean_and_the_width_law() -> None:
    """Hairs leaning down the page shift the horizontal strokes' ink down, more the deeper
    the brush goes; leaning up, up; and the line widens with depth."""
    base = BrushParams.from_config(BrushConfig())
    down = measure(_sheet_ink(replace(base, lean_dir_rad=np.pi / 2, lean_mm_per_mm=0.4)),
                   TuftSheet())
    up = measure(_sheet_ink(replace(base, lean_dir_rad=-np.pi / 2, lean_mm_per_mm=0.4)),
                 TuftSheet())
    lat_down, lat_up = np.array(down.lateral["right"]), np.array(up.lateral["right"])
    assert lat_down[-1] > 0.3 and lat_up[-1] < -0.3
    assert lat_down[-1] > lat_down[0] + 0.2 and lat_up[-1] < lat_up[0] - 0.2
    assert abs(np.mean(down.lateral["down"])) < 0.1  # a vertical stroke: no x shift
    w = np.array(down.width["right"])
    assert np.all(np.diff(w) > 0) and w[-1] > 2 * w[0]


def test_a_fit_recovers_a_known_brush_from_its_photographed_sheet(photo: SimpleNamespace) -> None:
    meas, reasons, info = measure_capture(photo.captured, photo.layout, TuftSheet(), "dlt")
    assert meas is not None, reasons
    assert info["rectification"].startswith("vision")
    fit = fit_tuft(meas, TuftSheet(), budget=60)
    true, got = predicted_curves(photo.brush), predicted_curves(fit.brush)
    mean = predicted_curves(mean_brush())
    err_w = np.median(np.abs(got["width_mm"] - true["width_mm"]))
    err_o = np.median(np.abs(got["end_offset_mm"] - true["end_offset_mm"]))
    assert err_w <= 0.15 and err_o <= 0.3  # the targets for the twin
    # the fit is what buys it: the library's mean brush predicts this one worse
    assert np.median(np.abs(mean["width_mm"] - true["width_mm"])) > err_w + 0.05
    assert fit.brush.width_per_mm == pytest.approx(KNOWN.width_per_mm, rel=0.2)
    dirn = np.angle(np.exp(1j * (fit.brush.lean_dir_rad - KNOWN.lean_dir_rad)))
    assert abs(dirn) < np.radians(30)
    assert fit.brush.lean_mm_per_mm == pytest.approx(KNOWN.lean_mm_per_mm, abs=0.1)
    assert set(fit.errors_mm) == {"width", "end_offset", "lateral", "arc_inset"}


@pytest.mark.parametrize("spoil, reason", [
    (lambda img: img[:, : int(0.6 * img.shape[1])].copy(), ("cut off", "not rectified")),
    (lambda img: cv2.GaussianBlur(img, (0, 0), 3.5), ("blurred", "not rectified")),
    (lambda img: np.full_like(img, 200), ("not rectified", "no ink")),
])
def test_a_bad_photo_of_the_sheet_is_refused_with_the_reason(photo: SimpleNamespace, spoil,
                                                              reason: tuple[str, ...]) -> None:
    meas, reasons, _ = measure_capture(spoil(photo.captured), photo.layout, TuftSheet(), "dlt")
    assert meas is None and reasons
    assert any(r.startswith(reason) for r in reasons), reasons


def test_the_good_photo_passes_the_checks(photo: SimpleNamespace) -> None:
    meas, reasons, _ = measure_capture(photo.captured, photo.layout, TuftSheet(), "dlt")
    assert reasons == [] and meas is not None


def _env(**kw) -> gym.Env:
    return gym.make("robodraw/Draw-v0", split="test", max_iterations=4, **kw)


def _simple_drawing() -> Drawing:
    """A T and an L of 2.7 mm lines on the 580 px canvas (0.3 mm/px)."""
    img = np.zeros((580, 580), np.uint8)
    for a, b in (((120, 150), (460, 150)), ((290, 150), (290, 450)),
                 ((120, 250), (120, 450)), ((120, 450), (230, 450))):
        cv2.line(img, a, b, 1, 9)
    return Drawing(img > 0, source="T and L")


def test_precompensation_on_the_true_twin_accepts_at_the_first_real_execution() -> None:
    """From z = 0 the first real execution is far too thin without pre-compensation; after
    rehearsing on a twin with the brush's true parameters it is accepted as it stands."""
    from agents.policy import make_policy

    d = _simple_drawing()
    plain = _env()
    make_policy("proportional-tuned", plain)
    _, info0 = plain.reset(seed=5, options={"drawing": d})
    assert not info0["accepted"] and "twin_executions" not in info0
    pre = _env(precompensate=5, twin="true")
    make_policy("proportional-tuned", pre)
    _, info = pre.reset(seed=5, options={"drawing": d})
    assert info["executions"] == 1 and info["accepted"], info["assessment"]["reasons"]
    assert 2 <= info["twin_executions"] <= 5 and info["twin"]["twin"] == "true"
    assert info["z_mm"] < -0.5  # the rehearsal pressed deeper than the preliminary z = 0


def test_without_a_corrector_to_rehearse_with_the_env_says_so() -> None:
    env = _env(precompensate=3, twin="mean")
    with pytest.raises(Exception, match="set_twin"):
        env.reset(seed=0)


def test_a_refused_twin_leaves_the_plain_loop_and_says_why(tmp_path: Path) -> None:
    """A camera too blurred to measure the sheet: no twin, the real loop runs as without."""
    from agents.policy import make_policy

    cfg = tmp_path / "sim.yaml"
    cfg.write_text("camera: {blur_sigma_px: 6.0}\n")
    env = _env(precompensate=5, twin="fit", sim_config=str(cfg))
    pol = make_policy("rule", env)
    obs, info = env.reset(seed=1)
    assert info["twin_executions"] == 0 and info["twin_refused"]
    assert info["executions"] == 1
    _, _, _, _, info = env.step(pol.predict(obs))
    assert info["executions"] == 2 and info["twin_executions"] == 0


def test_the_twin_learns_the_depth_the_real_brush_reaches() -> None:
    """A real line wider than the twin's for the same plan: the twin is taught to draw that
    plan deeper, and its next rehearsal of it draws wider."""
    from robodraw_env.rehearsal import Rehearsal, Rehearsed

    env = _env()
    d = env.unwrapped.corpus.sample(np.random.default_rng(0))
    plan = env.unwrapped.plan_for(d)
    plan.z_offset_mm = -1.0
    twin = TwinExecutor(BrushParams.from_config(BrushConfig()))
    twin.reset(np.random.default_rng(0))
    reh = Rehearsal(env.unwrapped.config, twin, corrector=None, budget=1)  # type: ignore[arg-type]
    reh._last = Rehearsed(plan.copy(), 1, False, width_ratio=1.0)
    reh.log.append({})
    wide = SimpleNamespace(width_px=1.4 * 6.0, target_width_px=6.0)
    before = twin.execute(plan, np.random.default_rng(0)).ink.sum()
    step = reh.learn(wide, plan)
    assert step > 0.1 and twin.depth_offset_mm == pytest.approx(step)
    assert twin.execute(plan, np.random.default_rng(0)).ink.sum() > 1.1 * before
    # a plan the twin did not rehearse teaches nothing
    other = plan.copy()
    other.z_offset_mm = -2.0
    assert reh.learn(wide, other) == 0.0


def test_a_brush_yaml_with_a_wrong_key_or_value_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "b.yaml"
    p.write_text("brush: {width_per_mm: 1.0, stifness_N_m: 3}\n")
    with pytest.raises(ConfigError, match="stifness_N_m"):
        load_twin_brush(p)
    p.write_text("brush: {width_per_mm: -1.0}\n")
    with pytest.raises(ConfigError, match="width_per_mm"):
        load_twin_brush(p)
    p.write_text("twin: {brush: {width_per_mm: 1.3}}\n")
    assert load_twin_brush(p).width_per_mm == 1.3
