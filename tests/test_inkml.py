"""Pen recordings (thesis §2.2, §7.3): InkML/CSV → plan with z from pressure, tilt to pitch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planners.inkml import InkConfig, plan_from_file, read_inkml
from planners.types import DrawingPlan
from robodraw_core.errors import InputError

HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<ink xmlns="http://www.w3.org/2003/InkML">
 <definitions>
  <context xml:id="ctx0">
   <inkSource xml:id="intuos">
    <traceFormat>
     <channel name="X" type="decimal" units="cm"/>
     <channel name="Y" type="decimal" units="cm"/>
     <channel name="F" type="integer" max="1000"/>
     <channel name="T" type="integer" units="ms"/>
     {extra}
    </traceFormat>
   </inkSource>
  </context>
 </definitions>
"""


def write(tmp_path: Path, body: str, extra: str = "", name: str = "pen.inkml") -> Path:
    p = tmp_path / name
    p.write_text(HEAD.format(extra=extra) + body + "\n</ink>\n", encoding="utf-8")
    return p


def test_pressure_maps_to_depth_one_unit_per_mm(tmp_path: Path) -> None:
    # F rises 0.2 → 1.0 → 0.4 of full scale over 40 ms; 1 unit (= full scale) → 1 mm deep
    p = write(tmp_path, '<trace contextRef="#ctx0" xml:id="s1">'
                        "1 1 200 0, 1.1 1 600 10, 1.2 1 1000 20, 1.3 1.1 700 30, 1.4 1.2 400 40</trace>")
    plan = plan_from_file(p, InkConfig(resample_ms=0))
    assert len(plan.strokes) == 1
    assert np.allclose(plan.strokes[0].z_per_point(), [-0.2, -0.6, -1.0, -0.7, -0.4])
    # resampled every 5 ms: linear interpolation of the same profile
    plan5 = plan_from_file(p, InkConfig(resample_ms=5))
    z = plan5.strokes[0].z_per_point()
    assert len(z) == 9 and z[1] == pytest.approx(-0.4) and z[4] == pytest.approx(-1.0)
    # configurable gain and a safety clip
    z2 = plan_from_file(p, InkConfig(resample_ms=0, mm_per_pressure_unit=2.0, max_depth_mm=1.5)).strokes[0].z_per_point()
    assert np.allclose(z2, [-0.4, -1.2, -1.5, -1.4, -0.8])


def test_physical_size_and_free_ends(tmp_path: Path) -> None:
    p = write(tmp_path, '<trace contextRef="#ctx0">0 0 500 0, 4 0 500 10, 4 2 500 20</trace>'
                        '<trace contextRef="#ctx0">1 1 500 100, 2 1 500 110</trace>')
    cfg = InkConfig(px_per_mm=2.0, margin_mm=5.0)
    plan = plan_from_file(p, cfg)
    assert plan.size_mm == pytest.approx((40 + 10, 20 + 10), abs=0.5)  # 4 x 2 cm drawing + margins
    s0 = plan.strokes[0]
    assert np.allclose(s0.points[0], [10, 10]) and np.allclose(s0.points[-1], [90, 50])
    assert len(plan.junctions) == 4 and {j.kind for j in plan.junctions} == {"free_end"}
    assert sorted(e for j in plan.junctions for e in j.ends) == [(0, "end"), (0, "start"), (1, "end"), (1, "start")]
    back = DrawingPlan.from_dict(plan.to_dict())
    assert np.allclose(back.strokes[1].points, plan.strokes[1].points, atol=1e-3)


def test_difference_encoding_and_tilt(tmp_path: Path) -> None:
    extra = '<channel name="OTx" type="decimal" units="deg"/><channel name="OTy" type="decimal" units="deg"/>'
    p = write(tmp_path, '<trace contextRef="#ctx0">2 3 500 0 30 0, \'0.1 \'0 \'0 \'10 0 30, 0.1 0 0 10 0 0</trace>',
              extra=extra)
    tr = read_inkml(p)[0]
    assert np.allclose(tr.xy_mm, [[20, 30], [21, 30], [22, 30]])
    assert np.allclose(tr.t_ms, [0, 10, 20])
    assert np.allclose(tr.pitch_deg, [30, 30, 0], atol=1e-9)
    assert tr.rotation_deg[0] == pytest.approx(0) and tr.rotation_deg[1] == pytest.approx(90)
    plan = plan_from_file(p, InkConfig(resample_ms=0))
    assert np.allclose(plan.strokes[0].pitch_deg, [30, 30, 0])


def test_pen_lift_splits_a_trace(tmp_path: Path) -> None:
    p = write(tmp_path, '<trace contextRef="#ctx0">0 0 300 0, 1 0 300 5, 2 0 0 10, 3 0 0 15, '
                        "4 0 300 20, 5 0 300 25</trace>")
    plan = plan_from_file(p, InkConfig(resample_ms=0))
    assert len(plan.strokes) == 2 and all(len(s.points) == 2 for s in plan.strokes)


def test_csv_matches_inkml(tmp_path: Path) -> None:
    csv = tmp_path / "pen.csv"
    csv.write_text("stroke,t,x,y,pressure,tilt_x,tilt_y\n"
                   "0,0,10,10,0.2,0,0\n0,10,11,10,0.6,0,0\n0,20,12,10,1.0,0,0\n"
                   "1,50,20,20,0.5,10,0\n1,60,21,20,0.5,10,0\n", encoding="utf-8")
    plan = plan_from_file(csv, InkConfig(resample_ms=0))
    assert len(plan.strokes) == 2
    assert np.allclose(plan.strokes[0].z_per_point(), [-0.2, -0.6, -1.0])
    assert np.allclose(plan.strokes[1].pitch_deg, [10, 10])


@pytest.mark.parametrize(("body", "match"), [
    ('<trace contextRef="#ctx0" xml:id="late">0 0 100 10, 1 0 100 5</trace>', r"late.*time T is not increasing"),
    ('<trace contextRef="#ctx0" xml:id="gap">0 0 100 0, ? 0 100 5</trace>', r"gap.*channel X.*NaN"),
    ('<trace contextRef="#ctx0" xml:id="short">0 0 100 0, 1 0</trace>', r"short.*point 1 has 2 values"),
    ('<trace contextRef="#nope">0 0 1 0</trace>', r"unknown contextRef '#nope'"),
    ('<trace contextRef="#ctx0">0 0 abc 0</trace>', r"not a number|cannot read"),
])
def test_bad_traces_are_named(tmp_path: Path, body: str, match: str) -> None:
    with pytest.raises(InputError, match=match):
        plan_from_file(write(tmp_path, body))


def test_missing_channel_and_malformed_files(tmp_path: Path) -> None:
    p = tmp_path / "noy.inkml"
    p.write_text('<ink xmlns="http://www.w3.org/2003/InkML"><traceFormat><channel name="X"/>'
                 '<channel name="F"/></traceFormat><trace xml:id="t7">1 2, 3 4</trace></ink>', encoding="utf-8")
    with pytest.raises(InputError, match=r"t7: missing channel Y"):
        plan_from_file(p)
    bad = tmp_path / "bad.inkml"
    bad.write_text("<ink><trace>1 2, 3 4</ink>", encoding="utf-8")
    with pytest.raises(InputError, match=r"bad.inkml: malformed XML at line 1"):
        plan_from_file(bad)
    with pytest.raises(InputError, match="expected a .inkml or .csv"):
        plan_from_file(tmp_path / "pen.txt")
    with pytest.raises(InputError, match="not found"):
        plan_from_file(tmp_path / "absent.inkml")
    nan = tmp_path / "nan.csv"
    nan.write_text("x,y,pressure\n1,2,0.5\n2,nan,0.5\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"line 3, column 'y'"):
        plan_from_file(nan)
    noy = tmp_path / "noy.csv"
    noy.write_text("x,pressure\n1,0.5\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"missing column 'y'"):
        plan_from_file(noy)


def test_device_units_trace_groups_and_time_offsets(tmp_path: Path) -> None:
    p = tmp_path / "dev.inkml"
    p.write_text("""<ink xmlns="http://www.w3.org/2003/InkML">
 <definitions>
  <traceFormat xml:id="tf"><channel name="X" units="dev"/><channel name="Y" units="dev"/>
   <channel name="F" max="255"/></traceFormat>
  <context xml:id="c" traceFormatRef="#tf">
   <inkSource><channelProperties>
    <channelProperty channel="X" name="resolution" value="1000" units="1/cm"/>
    <channelProperty channel="Y" name="resolution" value="1000" units="1/cm"/>
   </channelProperties></inkSource>
  </context>
 </definitions>
 <traceGroup contextRef="#c">
  <trace timeOffset="100">0 0 255, 500 0 255, 1000 0 51</trace>
 </traceGroup>
</ink>""", encoding="utf-8")
    tr = read_inkml(p)[0]
    assert np.allclose(tr.xy_mm, [[0, 0], [5, 0], [10, 0]])  # 1000 per cm: 0.01 mm per unit
    assert np.allclose(tr.t_ms, [100, 105, 110])  # no T channel: the tablet's 5 ms period
    plan = plan_from_file(p, InkConfig(resample_ms=0))
    assert np.allclose(plan.strokes[0].z_per_point(), [-1.0, -1.0, -0.2])
    assert plan.meta["traces"][0]["t0_ms"] == 100
