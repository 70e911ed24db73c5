"""The arm stub over real Zenoh: execution, refusal, idempotency, bad payloads."""

from __future__ import annotations

import json
import time
from typing import Any

from oos import msgs
from oos.msgs import ReplyCode


def test_plan_executes_and_state_shows_it(
    start_sim: Any, feedback_log: Any, plan_steps: Any
) -> None:
    sim = start_sim()
    log = feedback_log(sim)
    time.sleep(0.2)
    for i, step in enumerate(plan_steps):
        ack = sim.command(f"c{i}", step)
        assert ack.code == ReplyCode.OK, ack.message
        fb = log.terminal(f"c{i}")
        assert fb.status == msgs.FeedbackStatus.SUCCEEDED, fb.message
        assert log.of(f"c{i}")[0].status == msgs.FeedbackStatus.RUNNING
    state = sim.wait_idle()
    m9 = next(m for m in state.world.modules if m.id == "M9")
    assert tuple(m9.cell) == (-1, 0, 0)
    assert state.world.grasped is None and state.arm.grasped is None
    assert len(state.arm.joints) == 7


def test_impossible_command_is_refused_and_truth_unchanged(start_sim: Any, helpers: Any) -> None:
    sim = start_sim()
    before = sim.state()
    # M9 is locked to M8: unlocking M8 from M7 would leave M8 and M9 floating.
    ack = sim.command("bad", msgs.Unlock(a=("M8", "-x"), b=("M7", "+x")))
    assert ack.code == ReplyCode.INFEASIBLE and ack.id == "bad"
    # The stub replies with the rule's reason: which unlock, and that modules would float.
    assert ack.message.startswith("unlock(['M8', '-x'], ['M7', '+x']): "), ack.message
    assert "modules would float" in ack.message, ack.message
    after = sim.state()
    assert helpers.as_builtins(after.world) == helpers.as_builtins(before.world)
    # Picking the anchor is never legal.
    ack = sim.command("anchor", msgs.Pick(arm="worker", module="M0", face="-y"))
    assert ack.code == ReplyCode.INFEASIBLE and ack.message.endswith(": M0 is the anchor")


def test_duplicate_id_executes_once(start_sim: Any, feedback_log: Any, plan_steps: Any) -> None:
    sim = start_sim()
    log = feedback_log(sim)
    time.sleep(0.2)
    assert sim.command("dup", plan_steps[0]).code == ReplyCode.OK
    first = log.terminal("dup")
    again = sim.command("dup", plan_steps[0])
    assert again.code == ReplyCode.REPLAYED
    assert first.status == msgs.FeedbackStatus.SUCCEEDED
    assert again.feedback is not None and again.feedback.status == first.status
    sim.wait_idle()
    time.sleep(0.2)
    assert sum(f.terminal for f in log.of("dup")) == 1
    sim.proc.terminate()
    sim.proc.wait(timeout=5)
    report = json.loads(sim.report.read_text())
    assert report["executed"] == ["dup"] and report["violations"] == []


def test_malformed_payloads_get_format_error(start_sim: Any, plan_steps: Any) -> None:
    sim = start_sim()
    for bad in (b"", b"not json", b"[1, 2]", b'{"schema": "oos.arm.cmd/2", "id": "x"}'):
        ack = sim.raw_command(bad)
        assert ack.code == ReplyCode.FORMAT_ERROR, (bad, ack)
    ack = sim.raw_command(
        b'{"schema": "oos.arm.cmd/9", "id": "v", "deadline": 1, "step": '
        b'{"op": "lock", "a": ["M1", "+x"], "b": ["M2", "-x"]}}'
    )
    assert ack.code == ReplyCode.VALIDATION_ERROR and ack.id == "v"
    assert sim.command("good", plan_steps[0]).code == ReplyCode.OK


def test_late_and_busy(start_sim: Any, plan_steps: Any) -> None:
    sim = start_sim(speed="1")
    late = sim.command("late", plan_steps[0], deadline=time.time() - 1)
    assert late.code == ReplyCode.TIMEOUT
    assert sim.command("slow", plan_steps[0]).code == ReplyCode.OK  # 2 s at speed 1
    assert sim.state().busy == "slow"
    assert sim.command("other", plan_steps[0]).code == ReplyCode.BUSY


def test_state_query_forms(start_sim: Any) -> None:
    sim = start_sim()
    key = msgs.keys.arm_state("worker", "oos/simtest")
    empty = list(sim.session.get(key, timeout=5))
    assert len(empty) == 1 and empty[0].ok is not None
    assert msgs.decode(empty[0].ok.payload.to_bytes(), msgs.StateReply).id is None
    bad = list(sim.session.get(key, payload=b"{nope", timeout=5))
    assert len(bad) == 1 and bad[0].err is not None
    ack = msgs.decode(bad[0].err.payload.to_bytes(), msgs.Ack)
    assert ack.code == ReplyCode.FORMAT_ERROR
    assert sim.state().id == "q"  # and it keeps serving


def test_deadline_passes_while_running(start_sim: Any, feedback_log: Any, plan_steps: Any) -> None:
    sim = start_sim(speed="1")
    log = feedback_log(sim)
    time.sleep(0.2)
    before = sim.state().world.servicer
    ack = sim.command("tight", plan_steps[0], deadline=time.time() + 0.6)  # needs 2 s
    assert ack.code == ReplyCode.OK
    fb = log.terminal("tight", timeout=3)
    assert fb.status == msgs.FeedbackStatus.FAILED and fb.code == ReplyCode.TIMEOUT
    assert sim.wait_idle().world.servicer == before
