"""Run logs survive a crash: finished executions are kept and the run resumes identically."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

import robodraw_env  # noqa: F401
from agents.rule import RulePolicy
from agents.run_log.loop import run_logged


class Crash(Exception):
    pass


def _env():
    return gym.make("robodraw/DrawTrain-v0", max_iterations=6, min_iou=1.0)  # never accepted


def test_killed_run_resumes_without_re_executing(tmp_path, small_drawing):
    ref = run_logged(_env(), RulePolicy(), small_drawing, tmp_path / "ref", seed=4)

    calls = {"n": 0}

    def crash_after_three(info):
        calls["n"] += 1
        if info["executions"] == 3:
            raise Crash

    env = _env()
    with pytest.raises(Crash):
        run_logged(env, RulePolicy(), small_drawing, tmp_path / "run", seed=4, progress=crash_after_three)
    lines = (tmp_path / "run" / "log.jsonl").read_text().splitlines()
    assert [json.loads(x)["index"] for x in lines] == [1, 2, 3]

    executed = []
    env2 = _env()
    original = env2.unwrapped.executor.execute

    def counting(plan, rng):
        executed.append(1)
        return original(plan, rng)

    env2.unwrapped.executor.execute = counting
    out = run_logged(env2, RulePolicy(), small_drawing, tmp_path / "run", seed=4, resume=True)
    assert len(executed) == ref["iterations"] - 3  # nothing finished was executed again
    assert out["iterations"] == ref["iterations"]
    assert out["per_iteration"] == ref["per_iteration"]
    assert (tmp_path / "run" / "montage.png").is_file()


def test_resume_refuses_another_seed(tmp_path, small_drawing):
    run_logged(_env(), RulePolicy(), small_drawing, tmp_path / "r", seed=1)
    from robodraw_core.errors import InputError

    with pytest.raises(InputError, match="seed"):
        run_logged(_env(), RulePolicy(), small_drawing, tmp_path / "r", seed=2, resume=True)


@pytest.mark.parametrize("name", ["proportional", "ilc"])
def test_a_resumed_run_of_a_memoryful_policy_is_the_uninterrupted_run(tmp_path, small_drawing, name):
    """The proportional corrector's secant and ILC's brush factor live in the policy: they are
    saved with every execution and restored on resume, so the resumed run's depths and
    actions are the uninterrupted run's."""
    from agents.policy import make_policy

    env = _env()
    ref = run_logged(env, make_policy(name, env), small_drawing, tmp_path / "ref", seed=6)
    assert ref["iterations"] >= 3, "too short to interrupt"

    def crash_after_two(info):
        if info["executions"] == 2:
            raise Crash

    env = _env()
    with pytest.raises(Crash):
        run_logged(env, make_policy(name, env), small_drawing, tmp_path / "run", seed=6,
                   progress=crash_after_two)
    state = json.loads((tmp_path / "run" / "iter_02" / "state.json").read_text())
    assert "policy" in state
    env = _env()
    out = run_logged(env, make_policy(name, env), small_drawing, tmp_path / "run", seed=6,
                     resume=True)
    assert out["per_iteration"] == ref["per_iteration"]
    actions = [json.loads(x).get("action") for x in
               (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    ref_actions = [json.loads(x).get("action") for x in
                   (tmp_path / "ref" / "log.jsonl").read_text().splitlines()]
    assert actions == ref_actions


@pytest.mark.parametrize("name", ["rule", "proportional", "ilc",
                                  "agents/learned/models/slot_ppo.zip"])
def test_resume_after_every_execution_is_the_uninterrupted_run(tmp_path, small_drawing, name,
                                                              monkeypatch):
    """Every shipped policy, eight seeds, the run killed after each execution in turn and
    resumed: the same depths, figures and actions as the run that was never interrupted."""
    from agents.policy import make_policy
    from agents.run_log.record import RunLog

    # the end-of-run figure is drawn from the log (tested elsewhere); skip it to afford 8 seeds
    monkeypatch.setattr(RunLog, "write_progress", lambda self, entries: self.dir / "progress.png")
    for seed in range(8):
        env = _env()
        ref = run_logged(env, make_policy(name, env), small_drawing, tmp_path / f"ref{seed}",
                         seed=seed)
        ref_lines = (tmp_path / f"ref{seed}" / "log.jsonl").read_text().splitlines()
        ref_actions = [json.loads(x).get("action") for x in ref_lines]
        for k in range(1, ref["iterations"]):
            def crash_after(info, k=k):
                if info["executions"] == k:
                    raise Crash

            run_dir = tmp_path / f"run{seed}_{k}"
            env = _env()
            with pytest.raises(Crash):
                run_logged(env, make_policy(name, env), small_drawing, run_dir, seed=seed,
                           progress=crash_after)
            env = _env()
            out = run_logged(env, make_policy(name, env), small_drawing, run_dir, seed=seed,
                             resume=True)
            assert out["per_iteration"] == ref["per_iteration"], (name, seed, k)
            actions = [json.loads(x).get("action")
                       for x in (run_dir / "log.jsonl").read_text().splitlines()]
            assert actions == ref_actions, (name, seed, k)


class _FailsAt:
    """The env's own simulator, but execution ``at`` (1-based, counted by this object) is
    aborted as a robot's would be: nothing drawn, a reason given."""

    def __init__(self, inner, at: int) -> None:
        self.inner, self.at, self.n = inner, at, 0

    def reset(self, rng):
        self.inner.reset(rng)

    def execute(self, plan, rng):
        from robodraw_env.executor import Execution

        self.n += 1
        ex = self.inner.execute(plan, rng)
        if self.n == self.at:
            return Execution(captured=ex.captured, layout=ex.layout, aborted=True,
                             reason="controller: ALARM:1 (hard limit)", ink=ex.ink,
                             H_true=ex.H_true)
        return ex

    def close(self):
        self.inner.close()

    def __getattr__(self, name):
        return getattr(self.inner, name)


@pytest.mark.parametrize("at", [1, 3])
def test_an_aborted_execution_is_kept_and_never_acted_on(tmp_path, small_drawing, at):
    """A fault in execution ``at`` ends the run there; a resume keeps its files under its own
    index and continues from the last execution that was assessed (the preliminary scheme
    when it was the first): no correction is computed from the aborted one."""
    env = _env()
    env.unwrapped._executor = _FailsAt(env.unwrapped.executor, at)
    out = run_logged(env, RulePolicy(), small_drawing, tmp_path / "r", seed=2)
    assert out["iterations"] == at and "aborted" in out["reason"]
    faulted = tmp_path / "r" / f"iter_{at:02d}" / "assessment.json"
    before = faulted.read_bytes()
    ref = run_logged(_env(), RulePolicy(), small_drawing, tmp_path / "ref", seed=2)

    resumed = run_logged(_env(), RulePolicy(), small_drawing, tmp_path / "r", seed=2, resume=True)
    lines = [json.loads(x) for x in (tmp_path / "r" / "log.jsonl").read_text().splitlines()]
    assert [x["index"] for x in lines] == list(range(1, len(lines) + 1))
    assert faulted.read_bytes() == before  # the faulted execution's record survives
    assert "aborted" in lines[at - 1] and all("aborted" not in x for x in lines[at:])
    # after the aborted one the run goes on as if it had not happened: the same depths as
    # the run without the fault, from the execution before it
    z_after = [x["z_mm"] for x in lines[at:]]
    z_ref = [x["z_mm"] for x in json.loads(json.dumps(ref["per_iteration"]))][at - 1:]
    assert z_after == z_ref[:len(z_after)]
    assert resumed["iterations"] == len(lines)
