"""Calibration sheet (Fig 4.13–4.14, 5.3), the model fit, and the calibrate command."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from robodraw.cli import main
from robodraw_core.errors import InputError
from robodraw_env.sim import BrushConfig, SimExecutor
from robodraw_env.sim.calibration import CalibrationLayout, calibrate, calibration_plan
from robodraw_env.sim.fit import fit_calibration
from tests.test_sim_brush import FLAT

# the one-body model the fit inverts: the fast engine without hair splay or pen-down ramp
# k_n is a configured constant the fit divides by (not fitted); 0.05 N/mm makes the offset's
# growth with depth several grid steps of the sheet's measurement
TRUE = BrushConfig(friction_coeff=0.45, preload_N=0.06, normal_stiffness_N_mm=0.05,
                   width_per_mm=1.1, width_tip_mm=0.2,
                   engine="fast", lean_mm_per_mm=0.0, surrogate_elongation=0.35, descent_mm=0.0,
                   surrogate_friction_x=1.0,
                   accel_mm_s2=0.0)


def test_calibration_through_the_camera_measures_width_and_offset_growing_with_depth() -> None:
    cfg = replace(FLAT, brush=TRUE, render_camera=True)
    r = calibrate(SimExecutor(cfg), np.random.default_rng(0))  # rectified from the marks
    assert r.rectification.startswith("vision")
    w, off = np.array(r.width_mm), np.array(r.end_offset_mm)
    deep = np.array(r.z_mm) <= -0.6
    assert np.all(np.diff(w[deep]) > 0)
    # the offset grows with depth (measured on a 1/8 mm grid: equal neighbours allowed)
    assert np.all(np.diff(off[deep]) >= 0) and off[deep][-1] > off[deep][0] + 0.3
    # the camera measurement agrees with the sim's ground-truth ink to a camera pixel or so
    assert np.max(np.abs(w[deep] - np.array(r.extras["true_width_mm"])[deep])) < 0.3
    assert np.max(np.abs(off[deep] - np.array(r.extras["true_end_offset_mm"])[deep])) < 0.3


def test_fit_recovers_known_width_law_and_friction_from_a_calibration_sheet() -> None:
    r = calibrate(SimExecutor(replace(FLAT, brush=TRUE)), np.random.default_rng(0),
                  method="oracle")
    fit = fit_calibration(r, base=replace(BrushConfig(), normal_stiffness_N_mm=0.05))
    assert fit.width_per_mm == pytest.approx(TRUE.width_per_mm, rel=0.1)
    assert fit.friction_coeff == pytest.approx(TRUE.friction_coeff, rel=0.1)
    assert fit.preload_N == pytest.approx(TRUE.preload_N, rel=0.25)
    applied = fit.apply(BrushConfig())
    assert applied.friction_coeff == fit.friction_coeff


def test_calibration_plan_keeps_strokes_off_the_centre_mark_and_rejects_empty_z() -> None:
    plan = calibration_plan(CalibrationLayout())
    h, w = plan.image_shape
    assert all(s.points[:, 0].max() < w / 2 - 8 * plan.px_per_mm for s in plan.strokes)
    with pytest.raises(InputError):
        calibration_plan(CalibrationLayout(z_mm=()))


def test_calibrate_command_json(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    png = tmp_path / "cal.png"
    z = "0,-0.6,-1.2,-1.8,-2.4"
    assert main(["calibrate", "--json", "--z", z, "--plot", str(png), "--fit"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["z_mm"] == [0.0, -0.6, -1.2, -1.8, -2.4]
    assert len(out["width_mm"]) == len(out["end_offset_mm"]) == len(out["coverage"]) == 5
    assert out["width_mm"][4] > out["width_mm"][2] > out["width_mm"][1]
    assert "friction_coeff" in out["fit"] and png.stat().st_size > 0
    assert main(["calibrate", "--z", "a,b"]) == 2
    assert "--z" in capsys.readouterr().err
    assert main(["calibrate", "--z", "0.5,0.4", "--fit"]) == 2  # above the paper: nothing to fit
    assert "unbroken" in capsys.readouterr().err
