"""The thesis's case studies: bundled at the thesis's scales, replicated beside its numbers."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from agents.evaluation.case_fit import FitParam, case_loss
from agents.evaluation.replicate import EpisodeTrace, summarize, targets_met
from agents.evaluation.thesis_cases import CASES, case
from robodraw.cli import main
from robodraw_core.errors import InputError
from robodraw_env.sim.brush import BrushParams
from robodraw_env.sim.config import BrushConfig
from robodraw_env.sim.sim_executor import feed_for_scale


@pytest.mark.parametrize("n, size_cm, mm_per_px", [(1, (17.4, 17.4), 0.3),
                                                    (2, (3.29, 8.15), 0.12),
                                                    (3, (16.4, 7.89), 0.17)])
def test_case_drawings_are_at_the_thesis_sizes_and_scales(n: int, size_cm: tuple[float, float],
                                                          mm_per_px: float) -> None:
    d = CASES[n].load()
    assert 1.0 / d.px_per_mm == pytest.approx(mm_per_px, rel=0.01)
    h, w = d.shape
    margin = 0 if n == 1 else 20  # the thesis's reference rectangle sits 10 px in
    assert (w - margin) / d.px_per_mm / 10 == pytest.approx(size_cm[0], rel=0.01)
    assert (h - margin) / d.px_per_mm / 10 == pytest.approx(size_cm[1], rel=0.01)
    ys, xs = np.nonzero(d.ink)
    assert xs.min() >= 10 and ys.min() >= 10 and xs.max() < w - 10 and ys.max() < h - 10


def test_thesis_case_numbers() -> None:
    assert [CASES[n].accepted_at for n in (1, 2, 3)] == [7, 4, 4]
    assert [CASES[n].z_per_execution[-1] for n in (1, 2, 3)] == [-1.8, -1.2, -0.9]
    assert (CASES[2].dz_step_mm, CASES[2].dl_step_px) == (-0.4, 4.0)
    with pytest.raises(InputError, match="case: expected one of"):
        case(4)


def _trace(seed: int, connected: list[float], dz: float, accepted: int | None) -> EpisodeTrace:
    n = len(connected)
    return EpisodeTrace(seed, connected=connected, thickness=[0.1] * n,
                        z=[round(k * dz, 3) for k in range(n)], f1=[0.5] * n,
                        reopened=[[] for _ in range(n)], accepted_at=accepted)


def test_targets_and_loss_follow_the_thesis_numbers() -> None:
    c2 = CASES[2]
    like = [_trace(s, [0.1, 0.5, 1.0, 1.0], c2.dz_step_mm, 4) for s in range(3)]
    late = [_trace(s, [0.0, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0, 1.0], c2.dz_step_mm, 8)
            for s in range(3)]
    met = targets_met(summarize(like, case=c2))
    assert all(met.values()), met
    missed = targets_met(summarize(late, case=c2))
    assert not any(missed.values()), missed  # 4 executions late, 1.6 mm too deep
    assert case_loss(c2, like)["total"] == pytest.approx(0.0)
    lost = case_loss(c2, late)
    assert lost["accepted"] > 10 and lost["z"] > 10 and lost["junctions"] > 0
    never = [_trace(s, [0.0] * 10, c2.dz_step_mm, None) for s in range(3)]
    assert case_loss(c2, never)["total"] > lost["total"]


def test_fit_params_map_the_unit_interval_onto_their_log_range() -> None:
    p = FitParam("preload_N", 0.02, 0.3)
    assert p.from_unit(0.0) == pytest.approx(0.02) and p.from_unit(1.0) == pytest.approx(0.3)
    assert p.to_unit(p.from_unit(0.37)) == pytest.approx(0.37)
    assert p.from_unit(0.5) == pytest.approx(np.sqrt(0.02 * 0.3))  # log-uniform midpoint


def test_a_robot_streaming_pixels_moves_slower_over_a_finer_drawing() -> None:
    cfg = BrushConfig()
    bp = BrushParams.from_config(cfg)
    assert feed_for_scale(bp, cfg, 1 / 0.12).feed_mm_s == bp.feed_mm_s  # mm/s law: unchanged
    px = replace(cfg, feed_px_s=60.0)
    fine = feed_for_scale(bp, px, 1 / 0.12).feed_mm_s
    coarse = feed_for_scale(bp, px, 1 / 0.3).feed_mm_s
    assert fine == pytest.approx(60 * 0.12) and coarse == pytest.approx(60 * 0.3)
    jittered = replace(bp, feed_mm_s=bp.feed_mm_s * 1.1)  # the episode's random speed factor
    assert feed_for_scale(jittered, px, 1 / 0.3).feed_mm_s == pytest.approx(1.1 * coarse)


def test_replicate_case_2_reports_the_thesis_numbers_beside_its_own(capsys, tmp_path) -> None:
    plot = tmp_path / "cases.png"
    record = tmp_path / "figures" / "case2.json"
    code = main(["replicate", "--case", "2", "--seeds", "1", "--max-iterations", "3",
                 "--plot", str(plot), "--json", "--record", str(record)])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    rec = json.loads(record.read_text())  # what was printed, with how to redo it
    assert {k: rec[k] for k in out} == out
    assert rec["command"].startswith("robodraw replicate --case 2") or "pytest" in rec["command"]
    assert rec["seeds"] == 1 and rec["n_of"] == "episodes" and "medians" in rec["statistics"]
    assert rec["machine"]["cores"] >= 1 and "date" in rec
    s = out["summary"]
    assert out["case"] == 2 and out["drawing"] == "qinqing"
    assert s["thesis_accepted_at"] == 4 and s["thesis_z_accepted_mm"] == -1.2
    rows = s["per_execution"]
    assert [r["thesis_z"] for r in rows] == [0.0, -0.4, -0.8]
    assert rows[2]["thesis_connected"] == 1.0  # "every junction connected" at the 3rd
    # the rule presses by the case's step while strokes are thin (0.12 mm/px, 9 px lines)
    assert [r["z_median"] for r in rows] == pytest.approx([0.0, -0.4, -0.8], abs=1e-6)
    assert rows[0]["thickness_median"] < 0.3
    assert all(0.0 <= r["connected_median"] <= 1.0 for r in rows)
    assert set(out["targets"]) == {"accepted_4±1", "z_at_acceptance_-1.2±0.3"}
    assert plot.stat().st_size > 1000


def test_replicate_rejects_a_drawing_with_every_case(capsys) -> None:
    assert main(["replicate", "pavilion", "--case", "all", "--seeds", "1"]) != 0
    assert "a drawing goes with one case's steps" in capsys.readouterr().err


def test_the_transfer_check_uses_test_split_characters_at_the_cases_scales() -> None:
    from agents.evaluation.case_transfer import SCALES, UNSEEN_CHARS, unseen_drawing
    from robodraw_env.splits import in_split

    assert all(in_split(c, "test") for c in UNSEEN_CHARS)
    assert not set(UNSEEN_CHARS) & set("親情虎")  # none of the fitted cases' characters
    small = unseen_drawing(UNSEEN_CHARS[0], SCALES["small"])
    assert 1 / small.px_per_mm == pytest.approx(0.12)
    assert small.shape[0] / small.px_per_mm == pytest.approx(40.8)  # a 4 cm character
    assert SCALES["small"].case == 2 and SCALES["large"].case == 1
