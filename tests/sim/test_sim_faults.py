"""Injected faults over real Zenoh: jammed lock, ungraspable face, failure N, link drop."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from oos import msgs
from oos.msgs import FeedbackStatus, ReplyCode
from oos.sim.faults import load_faults


def _run_to(sim: Any, log: Any, steps: list[msgs.Step], upto: int) -> None:
    for i, step in enumerate(steps[:upto]):
        assert sim.command(f"s{i}", step).code == ReplyCode.OK
        assert log.terminal(f"s{i}").status == FeedbackStatus.SUCCEEDED


def test_jammed_lock_fails_with_fault(start_sim: Any, feedback_log: Any, plan_steps: Any) -> None:
    unlock = plan_steps[2]
    assert isinstance(unlock, msgs.Unlock)
    jam = f"{unlock.a[0]}:{unlock.a[1]},{unlock.b[0]}:{unlock.b[1]}"
    sim = start_sim("--jam-lock", jam)
    log = feedback_log(sim)
    time.sleep(0.2)
    _run_to(sim, log, plan_steps, 2)
    before = sim.state()
    for cid in ("u1", "u2"):  # persistently
        assert sim.command(cid, unlock).code == ReplyCode.OK
        fb = log.terminal(cid)
        assert fb.status == FeedbackStatus.FAILED and fb.code == ReplyCode.EXECUTION_ERROR
        assert fb.fault == msgs.JammedLock(a=unlock.a, b=unlock.b)
    after = sim.state()
    assert after.world.locks == before.world.locks
    assert after.world.faults == (msgs.JammedLock(a=unlock.a, b=unlock.b),)


def test_ungraspable_face_and_failure_n(start_sim: Any, feedback_log: Any, plan_steps: Any) -> None:
    pick = plan_steps[1]
    assert isinstance(pick, msgs.Pick)
    sim = start_sim("--ungraspable", f"{pick.module}:{pick.face}", "--fail", "1:TIMEOUT")
    log = feedback_log(sim)
    time.sleep(0.2)
    assert sim.command("p0", plan_steps[0]).code == ReplyCode.OK
    fb = log.terminal("p0")
    assert fb.status == FeedbackStatus.FAILED and fb.code == ReplyCode.TIMEOUT and fb.fault is None
    assert sim.command("p1", plan_steps[0]).code == ReplyCode.OK  # a new id runs it again
    assert log.terminal("p1").status == FeedbackStatus.SUCCEEDED
    assert sim.command("p2", pick).code == ReplyCode.OK
    fb = log.terminal("p2")
    assert fb.code == ReplyCode.EXECUTION_ERROR
    assert fb.fault == msgs.UngraspableFace(face=(pick.module, pick.face))
    assert sim.wait_idle().world.grasped is None


@pytest.mark.parametrize("stub_listens", [False, True], ids=["stub-connects", "stub-listens"])
def test_link_drop_token_goes_and_comes_back(
    start_sim: Any, feedback_log: Any, plan_steps: Any, helpers: Any, stub_listens: bool
) -> None:
    sim = start_sim("--drop-link", "2:1.5", speed="4", stub_listens=stub_listens)
    log = feedback_log(sim)
    time.sleep(0.2)
    _run_to(sim, log, plan_steps, 1)
    assert sim.command("s1", plan_steps[1]).code == ReplyCode.OK  # drops after this Ack
    helpers.wait_for(lambda: not sim.alive(), 3, "the token to disappear")
    helpers.wait_for(sim.alive, 10, "the token to come back")
    # The pick finished on the ground truth while the link was down; its feedback was lost.
    state = sim.wait_idle()
    assert state.world.grasped is not None
    assert not any(f.terminal for f in log.of("s1"))
    replay = sim.command("s1", plan_steps[1])
    assert replay.code == ReplyCode.REPLAYED and replay.feedback is not None
    assert replay.feedback.status == FeedbackStatus.SUCCEEDED


def test_crash_and_feedback_copies(start_sim: Any, feedback_log: Any, plan_steps: Any) -> None:
    sim = start_sim("--crash-at", "2", "--duplicate-feedback", "--feedback-delay", "0.2")
    log = feedback_log(sim)
    time.sleep(0.2)
    t = time.time()
    assert sim.command("a", plan_steps[0]).code == ReplyCode.OK
    log.terminal("a")
    assert time.time() - t >= 0.2
    time.sleep(0.3)
    assert [f.status for f in log.of("a")].count(FeedbackStatus.SUCCEEDED) == 2
    assert sim.command("b", plan_steps[1]).code == ReplyCode.OK
    assert sim.proc.wait(timeout=5) == 17
    assert json.loads(sim.report.read_text())["executed"] == ["a"]


def test_fault_script(tmp_path: Path) -> None:
    f = tmp_path / "faults.yaml"
    f.write_text(
        "fail: [{command: 3, code: EXECUTION_ERROR}]\n"
        'jammed_locks: [[[M9, "-x"], [M8, "+x"]]]\n'
        'ungraspable_faces: [[M9, "+y"]]\n'
        "link_drops: [{command: 2, seconds: 3}]\n"
        "crash_at: 5\nfeedback_delay: 0.5\nduplicate_feedback: true\n"
    )
    plan = load_faults(f)
    assert plan.fail == {3: ReplyCode.EXECUTION_ERROR} and plan.link_drops == {2: 3.0}
    assert plan.jammed_locks == {frozenset({("M9", "-x"), ("M8", "+x")})}
    assert plan.ungraspable_faces == {("M9", "+y")} and plan.crash_at == 5
    assert plan.feedback_delay == 0.5 and plan.duplicate_feedback
