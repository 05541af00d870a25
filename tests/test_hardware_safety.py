"""Safety envelope, program generation and hardware profiles (no port needed)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hardware.faults import SafetyError
from hardware.profile import AxisRange, HardwareProfile, load_profile
from hardware.program import build_program, px_to_machine
from hardware.protocol import parse_program, parse_reply, parse_status
from hardware.safety import SafetyEnvelope
from robodraw_core.errors import ConfigError
from tests.hardware_helpers import small_plan

ROOT = Path(__file__).resolve().parents[1]


def test_program_lands_where_the_profile_places_the_sheet() -> None:
    prof = HardwareProfile()
    plan = small_plan(z=-1.2)
    prog = build_program(plan, prof, start=(0.0, 0.0, 10.0, 0.0, 0.0))
    moves = prog.motion_lines
    # first stroke's first point: image (10, 20) px -> origin + (3, -6) mm with y flipped
    first_xy = next(m for m in moves if m.stroke_id == 0).target
    assert first_xy is not None
    assert first_xy[0] == pytest.approx(prof.sheet.origin_x_mm + 10 / plan.px_per_mm, abs=1e-3)
    assert first_xy[1] == pytest.approx(prof.sheet.origin_y_mm - 20 / plan.px_per_mm, abs=1e-3)
    drawn = [m.target[2] for m in moves if m.target is not None and m.target[2] < prof.motion.pen_up_z_mm]
    assert drawn and all(z == pytest.approx(-1.2) for z in drawn)
    assert moves[-1].target is not None and moves[-1].target[2] == prof.motion.pen_up_z_mm
    x, y = px_to_machine(np.array([[0.0, 0.0]]), plan, prof)
    assert (x[0], y[0]) == (prof.sheet.origin_x_mm, prof.sheet.origin_y_mm)


def test_plan_inside_the_envelope_passes_both_checks() -> None:
    prof = HardwareProfile()
    env = SafetyEnvelope.from_profile(prof)
    plan = small_plan()
    env.check_plan(plan, prof)
    assert env.check_program(build_program(plan, prof, (0, 0, 10, 0, 0)).lines) > 0


def test_huge_elongation_is_refused_naming_stroke_point_axis_and_limit() -> None:
    prof = replace(HardwareProfile(), sheet=replace(HardwareProfile().sheet, origin_x_mm=5.0))
    plan = small_plan()
    plan.elongate(1, "start", 200.0)  # 60 mm backwards from x = 5 mm: X < 0
    env = SafetyEnvelope.from_profile(prof)
    with pytest.raises(SafetyError) as exc:
        env.check_plan(plan, prof)
    msg = str(exc.value)
    assert "stroke 2 (id 1) point 0" in msg and "axis X" in msg and "safety.x.min 0" in msg
    # the program check (what the driver re-checks) refuses it too
    with pytest.raises(SafetyError, match="axis X"):
        env.check_program(build_program(plan, prof, (0, 0, 10, 0, 0)).lines)


def test_depth_below_the_paper_is_refused_by_the_depth_limit() -> None:
    prof = HardwareProfile()  # max_depth_mm 3 below pen_down_z 0; the Z axis itself goes to -4
    plan = small_plan(z=-1.0)
    plan.z_offset_mm = -2.5  # z = -3.5: inside the axis, beyond the depth limit
    env = SafetyEnvelope.from_profile(prof)
    with pytest.raises(SafetyError, match=r"axis Z = -3.5 mm is below the depth limit -3"):
        env.check_plan(plan, prof)


def test_raw_lines_are_checked_word_by_word() -> None:
    env = SafetyEnvelope.from_profile(HardwareProfile())
    env.check("G1 X10 Y10 F1000")
    env.check("G21")
    for bad, what in [("G1 X900 F100", "axis X"), ("G1 Z-10 F100", "axis Z"),
                      ("G1 B60 F100", "axis B"), ("G1 X10 F20000", "feed"),
                      ("G1 Z1 F5000", "max_feed_z"), ("G1 X1..2", "cannot verify")]:
        with pytest.raises(SafetyError, match=what if what != "cannot verify" else "not a line"):
            env.check(bad)


def test_feed_limits_apply_to_program_lines() -> None:
    prof = HardwareProfile()
    env = SafetyEnvelope(replace(prof.safety, max_feed_z_mm_min=100.0), 0.0)
    lines = parse_program("G0 Z5\nG1 X10 Y10 F1000\nG1 Z-1 F300\n", (0, 0, 10, 0, 0))
    with pytest.raises(SafetyError, match="max_feed_z_mm_min 100"):
        env.check_program(lines)


def test_example_profile_loads_and_bad_profiles_name_the_field(tmp_path: Path) -> None:
    prof = load_profile(ROOT / "configs/hardware/example.yaml")
    assert prof.safety.x == AxisRange(0.0, 800.0) and prof.safety.y == AxisRange(0.0, 700.0)
    assert prof.deepest_z_mm == -3.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("motion: {pen_up_z_mm: 200.0}\n")
    with pytest.raises(ConfigError, match=r"bad.yaml.*pen_up_z_mm \(200.0\) lies outside safety.z"):
        load_profile(bad)
    bad.write_text("serial: {prot: /dev/ttyUSB0}\n")
    with pytest.raises(ConfigError, match="unknown key.*prot"):
        load_profile(bad)
    bad.write_text("motion: {draw_feed_mm_min: 9000.0}\n")
    with pytest.raises(ConfigError, match="exceeds safety.max_feed_xy_mm_min"):
        load_profile(bad)


def test_replies_and_status_reports_parse() -> None:
    assert parse_reply("ok").kind == "ok"
    r = parse_reply("ALARM:2")
    assert r is not None and r.kind == "alarm" and "soft limit" in r.meaning
    assert parse_reply("[MSG:Caution: Unlocked]") is None
    st = parse_status("<Idle|MPos:1.000,2.500,-0.300,0.000,5.000|FS:0,0>")
    assert st is not None and st.idle and st.mpos == (1.0, 2.5, -0.3, 0.0, 5.0)


def test_a_travel_move_that_stays_put_is_not_a_plunge() -> None:
    # the next stroke starts where the last ended: the travel G1 moves nothing, at travel feed
    env = SafetyEnvelope.from_profile(HardwareProfile())
    lines = parse_program("G0 Z5\nG1 X10 Y10 F6000\nG1 X10 Y10 F6000\nG1 Z-1 F300\n", (0, 0, 10, 0, 0))
    assert env.check_program(lines) == 4


def _plan_ranges(plan, prof: HardwareProfile) -> dict[str, tuple[float, float]]:  # noqa: ANN001
    pts = np.vstack([t.points for t in plan.trajectories()])
    x, y = px_to_machine(pts, plan, prof)
    z = np.concatenate([np.asarray(t.z_mm, float) for t in plan.trajectories()])
    z = z + prof.motion.pen_down_z_mm
    a = np.concatenate([np.asarray(t.rotation_deg, float) for t in plan.trajectories()])
    return {"X": (x.min(), x.max()), "Y": (y.min(), y.max()), "Z": (z.min(), z.max()),
            "A": (a.min(), a.max()), "B": (0.0, 0.0)}


@pytest.mark.parametrize("axis", ["X", "Y", "Z", "A", "B"])
@pytest.mark.parametrize("low", [True, False])
def test_every_axis_and_both_bounds_refuse_plans_and_raw_lines(axis: str, low: bool) -> None:
    prof = HardwareProfile()
    plan = small_plan(z=-1.0, rotation=10.0)
    lo, hi = _plan_ranges(plan, prof)[axis]
    base = getattr(prof.safety, axis.lower())
    # a range that leaves the plan's extreme on this side 0.5 units outside
    rng = AxisRange(lo + 0.5, max(hi, lo + 0.5) + 10.0) if low else \
        AxisRange(min(lo, hi - 0.5) - 10.0, hi - 0.5)
    safety = replace(prof.safety, **{axis.lower(): rng}, max_depth_mm=50.0)
    env = SafetyEnvelope(safety, prof.motion.pen_down_z_mm)
    side = "below" if low else "above"
    with pytest.raises(SafetyError, match=f"axis {axis} .* {side} safety.{axis.lower()}."
                                          f"{'min' if low else 'max'}"):
        env.check_plan(plan, prof)
    # the same limit holds for a raw line, one unit beyond it
    beyond = (rng.min - 1.0) if low else (rng.max + 1.0)
    with pytest.raises(SafetyError, match=f"axis {axis} = .* is {side}"):
        env.check(f"G1 {axis}{beyond:.3f} F100")
    inside = 0.5 * (rng.min + rng.max)
    env.check(f"G1 {axis}{inside:.3f} F100")  # and a line inside passes
    assert base  # the profile's own range is untouched


def test_a_raw_feed_move_needs_a_feed_rate_set_by_it_or_an_earlier_line() -> None:
    env = SafetyEnvelope.from_profile(HardwareProfile())
    with pytest.raises(SafetyError, match="G1 without a feed rate .* error:22"):
        env.check("G1 X10 Y10")  # grblHAL: error:22, and every later motion too
    env.check("G0 X5 Y5")  # a rapid needs none
    env.check("G1 X10 Y10 F1200")
    env.check("G1 X12 Y10")  # the modal feed 1200
    env.check("X14 Y10")  # modal G1 at the modal feed
    with pytest.raises(SafetyError, match="max_feed_z_mm_min .* earlier line"):
        env.check("G1 Z-1")  # a plunge at the modal 1200 mm/min exceeds the Z limit 1000
    env.reset_modal()  # a soft reset forgets both
    with pytest.raises(SafetyError, match="error:22"):
        env.check("G1 X10")
    env.check("G0 X1")
    with pytest.raises(SafetyError, match="error:22"):
        env.check("G2 X10 Y10 I1 J0")
