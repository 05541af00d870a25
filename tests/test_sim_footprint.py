"""Chapter 7: footprint video rendering, segmentation, region properties, fit."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from robodraw.cli import main
from robodraw_core.errors import InputError
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig
from robodraw_env.sim.fit import fit_footprints
from robodraw_env.sim.footprint_video import (
    VideoSettings,
    characterize,
    read_frames,
    region_properties,
    render_video,
    spiral_trajectory,
    write_frames,
)


def test_region_properties_of_a_known_ellipse() -> None:
    m = np.zeros((120, 160), np.uint8)
    cv2.ellipse(m, (80, 60), (40, 15), -30.0, 0, 360, 1, -1)  # cv2 angle: clockwise on screen
    p = region_properties(m.astype(bool))
    assert p["cx"] == pytest.approx(80, abs=0.5) and p["cy"] == pytest.approx(60, abs=0.5)
    assert p["major"] == pytest.approx(80, rel=0.03) and p["minor"] == pytest.approx(30, rel=0.05)
    assert p["eccentricity"] == pytest.approx(np.sqrt(1 - (15 / 40) ** 2), abs=0.02)
    assert p["orientation_deg"] == pytest.approx(30.0, abs=1.5)  # counter-clockwise positive
    assert p["area"] == pytest.approx(np.pi * 40 * 15, rel=0.06)  # cv2 fills the rim too


def test_video_footprints_follow_pressure_and_union_is_the_stroke(tmp_path) -> None:
    traj = spiral_trajectory(duration_s=2.0)
    v = VideoSettings()
    frames, truth = render_video(traj, BrushParams.from_config(BrushConfig()),
                                 np.random.default_rng(0), v)
    write_frames(frames, tmp_path / "frames", v.fps)
    rep = characterize(read_frames(tmp_path / "frames"), v.fps, v.px_per_mm)
    area = np.array([f["area"] for f in rep.frames])
    depth = truth["depth_mm"]
    # more pressure, bigger footprint (Fig 7.4); centroids sit on the true tip (Fig 7.5)
    assert np.corrcoef(area, depth)[0, 1] > 0.9
    seen = area > 20
    cen = np.array([[f["cx"], f["cy"]] for f in rep.frames])[seen]
    assert np.max(np.linalg.norm(cen - truth["tip_px"][seen], axis=1)) < 1.0
    # the tip trails the commanded position (the offset effect seen from below)
    assert np.median(np.linalg.norm(truth["holder_px"][seen] - cen, axis=1)) > 3.0
    assert rep.union.sum() > 3 * area.max()


def test_fit_recovers_brush_dynamics_from_a_footprint_video() -> None:
    true = BrushConfig(friction_coeff=0.45, drag_Ns_m_per_mm=0.8, damping_Ns_m=0.35,
                       preload_N=0.06, width_per_mm=1.1, drag_elongation=0.5)
    traj = spiral_trajectory(duration_s=3.0)
    v = VideoSettings()
    frames, _ = render_video(traj, BrushParams.from_config(true), np.random.default_rng(1), v)
    fit = fit_footprints(characterize(frames, v.fps, v.px_per_mm), traj, v)
    assert fit.friction_coeff == pytest.approx(0.45, rel=0.05)
    assert fit.preload_N == pytest.approx(0.06, rel=0.1)
    assert fit.drag_Ns_m_per_mm == pytest.approx(0.8, rel=0.1)
    assert fit.damping_Ns_m == pytest.approx(0.35, rel=0.15)
    assert fit.width_per_mm == pytest.approx(1.1, rel=0.1)
    assert fit.drag_elongation == pytest.approx(0.5, rel=0.15)


def test_footprint_command(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    avi = tmp_path / "spring.avi"
    assert main(["footprint", str(avi), "--simulate", "spring", "--json",
                 "--plot", str(tmp_path / "fp.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_frames"] == len(out["area"]) > 50 and out["frames_touching"] > 40
    assert (tmp_path / "fp.png").stat().st_size > 0
    assert main(["footprint", str(tmp_path / "missing")]) == 2
    assert "not found" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError):
        read_frames(tmp_path / "empty")  # a folder without frames
