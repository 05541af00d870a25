"""A whole episode on the emulator: the bundled tiger drawn three times with the shipped
example profile (only the port changed), under grblHAL's planner buffer and motion timing
(20x faster here; ``robodraw bench --only hardware`` runs it at real timing). Every execution
completes, the planner really fills, each M2's ok waits for the queued motion, and no byte
outside the envelope or the controller's axes is sent."""

from __future__ import annotations

from hardware.emulated_episode import run_episode
from hardware.protocol import AXES, parse_block
from hardware.safety import SafetyEnvelope


def test_tiger_episode_on_the_example_profile_completes_every_execution() -> None:
    r = run_episode("tiger", time_scale=0.05, max_iterations=3, planner_blocks=100)
    ex = r["executions"]
    assert len(ex) == 3 and r["reason"] == "iteration budget" and r["timeouts"] == 0
    for e in ex:
        assert not e["aborted"], e["reason"]
        assert e["lines_sent"] == e["lines_total"] > 100 and e["final_state"] == "Idle"
    assert r["max_planned"] == 100  # the planner really filled ...
    # ... so each M2's ok came as late as the remaining motion (> 10 s at real timing)
    assert len(r["m2_ok_latency_s"]) == 3 and min(r["m2_ok_latency_s"]) > 0.05 * 10.0
    assert r["overflows"] == 0 and r["resets_in_motion"] == 0
    # zero bytes outside the envelope or the controller's axes
    env = SafetyEnvelope.from_profile(r["profile"])
    assert r["targets"]
    for t in r["targets"]:
        assert all(env.axis_violation(a, v) is None for a, v in zip(AXES, t)), t
    for line in r["emulator_log"]:
        if line and not line.startswith("$"):
            words = parse_block(line).words
            assert set(words) & set(AXES) <= set(r["axes"]), line
            assert not ({"X", "Y", "Z"} & set(words)) or line.startswith("G53 "), line
    # the tiger has no rotation or pitch: A and B are never sent
    assert not any(w in ln for ln in r["emulator_log"] for w in (" A", " B"))
