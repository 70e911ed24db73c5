"""The arm stub's safe stop (`<ns>/arm/worker/stop`, msgs README "stop") over real Zenoh."""

from __future__ import annotations

import json
import time
from typing import Any

from oos import msgs
from oos.msgs import FeedbackStatus, ReplyCode, keys


def _stop(sim: Any, payload: bytes) -> msgs.Ack:
    """Send bytes on the stop key; the one reply, decoded as an Ack."""
    replies = list(
        sim.session.get(keys.arm_stop("worker", "oos/simtest"), payload=payload, timeout=5)
    )
    assert len(replies) == 1 and replies[0].ok is not None, "expected one ok reply"
    return msgs.decode(replies[0].ok.payload.to_bytes(), msgs.Ack)


def _stop_msg(sim: Any, sid: str, command: str | None = None) -> msgs.Ack:
    return _stop(sim, msgs.encode(msgs.ArmStop(id=sid, command=command)))


def test_stop_halts_a_place_and_keeps_the_grasp(
    start_sim: Any, feedback_log: Any, plan_steps: Any, helpers: Any
) -> None:
    sim = start_sim(speed="2")  # the place takes 0.75 s: three motion segments
    log = feedback_log(sim)
    time.sleep(0.2)
    for i, step in enumerate(plan_steps[:4]):  # up to the place: M9 held, off the stack
        assert sim.command(f"c{i}", step).code == ReplyCode.OK
        assert log.terminal(f"c{i}").status == FeedbackStatus.SUCCEEDED
    place = plan_steps[4]
    assert isinstance(place, msgs.Place)
    before = sim.state()
    assert before.arm.grasped is not None
    assert sim.command("place", place).code == ReplyCode.OK
    ack = _stop_msg(sim, "s1", "place")
    assert ack.code == ReplyCode.OK and ack.id == "s1" and "stopping place" in ack.message
    fb = log.terminal("place", timeout=5)
    assert fb.status == FeedbackStatus.FAILED and fb.code == ReplyCode.EXECUTION_ERROR
    assert fb.message == "stopped" and fb.fault is None and fb.progress < 1.0
    after = sim.wait_idle()
    assert helpers.as_builtins(after.world) == helpers.as_builtins(before.world)
    assert after.arm.grasped == before.arm.grasped  # the grasp is kept
    # The stopped command stays ended: a resend is REPLAYED with the stop's feedback.
    again = sim.command("place", place)
    assert again.code == ReplyCode.REPLAYED and again.feedback is not None
    assert again.feedback.message == "stopped"
    # The same place under a new id runs to its end: stopping took nothing away.
    assert sim.command("place2", place).code == ReplyCode.OK
    assert log.terminal("place2").status == FeedbackStatus.SUCCEEDED
    report = json.loads(sim.report.read_text())
    assert "place" not in report["executed"] and "place2" in report["executed"]
    entry = next(c for c in report["commands"] if c["id"] == "place")
    assert entry["applied"] is False and entry["message"] == "stopped"
    assert report["violations"] == []


def test_stop_is_idempotent_and_harmless_when_nothing_runs(
    start_sim: Any, feedback_log: Any, plan_steps: Any, helpers: Any
) -> None:
    sim = start_sim(speed="1")
    log = feedback_log(sim)
    time.sleep(0.2)
    before = sim.state()
    idle = _stop_msg(sim, "s0")
    assert idle.code == ReplyCode.OK and "nothing" in idle.message
    assert sim.command("slow", plan_steps[0]).code == ReplyCode.OK  # 2 s at speed 1
    other = _stop_msg(sim, "s1", "not-this-one")
    assert other.code == ReplyCode.OK and "not running" in other.message
    assert sim.state().busy == "slow"  # a stop for another command changed nothing
    assert _stop_msg(sim, "s2").code == ReplyCode.OK  # null command: whatever runs
    again = _stop_msg(sim, "s2")
    assert again.code == ReplyCode.REPLAYED and again.id == "s2"
    fb = log.terminal("slow", timeout=5)
    assert fb.message == "stopped" and fb.status == FeedbackStatus.FAILED
    late = _stop_msg(sim, "s3", "slow")
    assert late.code == ReplyCode.OK and "already failed" in late.message
    after = sim.wait_idle()
    assert helpers.as_builtins(after.world) == helpers.as_builtins(before.world)
    time.sleep(0.3)
    assert sum(f.terminal for f in log.of("slow")) == 1  # one terminal feedback, however many stops


def test_bad_stop_payloads_get_a_code_and_the_node_keeps_serving(
    start_sim: Any, plan_steps: Any
) -> None:
    sim = start_sim()
    deep = b'{"schema": "oos.arm.stop/2", "id": ' + b"[" * 1000 + b"]" * 1000 + b"}"
    for bad in (b"", b"{", b"[1]", b'{"schema": "oos.arm.stop/2"}', b"\xff\xfe"):
        ack = _stop(sim, bad)
        assert ack.code == ReplyCode.FORMAT_ERROR, (bad[:40], ack)
    # Too deep for the decoder, or over the message's size limit: refused either way.
    refused = (ReplyCode.FORMAT_ERROR, ReplyCode.VALIDATION_ERROR)
    assert _stop(sim, deep).code in refused
    ack = _stop(sim, b'{"schema": "oos.arm.stop/7", "id": "v"}')
    assert ack.code == ReplyCode.VALIDATION_ERROR and ack.id == "v"
    cmd = msgs.ArmCommand(id="c", deadline=time.time() + 30, step=plan_steps[0])
    assert _stop(sim, msgs.encode(cmd)).code in (ReplyCode.FORMAT_ERROR, ReplyCode.VALIDATION_ERROR)
    assert sim.command("good", plan_steps[0]).code == ReplyCode.OK
    assert sim.proc.poll() is None
