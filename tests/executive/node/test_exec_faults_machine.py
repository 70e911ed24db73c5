"""The executive under faults, at the level of its state machine (docs/executive.md): one
test (or a few) per fault found by feeding the decision core inputs the way the node does,
with a scripted arm (`core_driver`). Each failed on the executive before the state machine
was written down; the names say which rule holds.

Faults: 1 a late BUSY undid an abort; 2 a step after a missed deadline had none; 4 refused
commands looped; 5 a command still on the arm was forgotten; 6 a restart resent without
reading the arm; 9 a state reply naming other modules raised; 12 abort left the arm running;
13 presence and query handling.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from core_driver import (
    OK,
    C,
    Driver,
    answer_queries,
    commands,
    goal_of,
    queries,
    started,
    stops,
)

from oos import msgs
from oos.executive.world.snapshot import differences, world_snapshot


# -- 1. a late BUSY must not undo an abort ----------------------------------------------------
def test_fault01_a_late_busy_after_an_abort_dispatches_nothing() -> None:
    d = Driver()
    first = started(d)
    assert d.tc(msgs.Abort(id="a1")).code == OK
    sent = len(d.commands())
    d.ack(first.id, C.BUSY, "executing something else")  # the aborted step never ran
    for _ in range(4):
        answer_queries(d, d.tick(dt=5.0))
        d.state_reply()
    assert len(d.commands()) == sent
    assert d.state() == "aborted"


# -- 2. every dispatched step keeps a deadline --------------------------------------------------
def test_fault02_a_step_dispatched_after_a_missed_deadline_still_has_one() -> None:
    d = Driver(step_timeout=30.0)
    p1 = started(d)
    d.ack(p1.id)
    d.tick(dt=40.0)  # no feedback by the deadline: the executive reads the arm
    d.succeed(p1, dt=1.0)  # the feedback was only late
    last = d.commands()[-1]
    if last.id != p1.id:  # dispatched at once: the arm runs it while it answers
        d.ack(last.id)
        d.state_reply(busy=last.id)
    else:
        d.state_reply()
    p2 = d.commands()[-1]
    assert p2.id != p1.id
    d.ack(p2.id)
    assert d.state() == "executing"
    out = d.tick(dt=1000.0)  # p2's feedback is lost too
    assert queries(out) or commands(out) or stops(out), "nothing acts on a missed deadline"


# -- 4. refused commands: a capped number of retries with backoff, then a safe hold ------------
def test_fault04_refused_commands_end_in_a_safe_hold_with_the_reason() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id, C.TIMEOUT, "arrived after its deadline")
    out = d.state_reply()  # even an immediate answer: the retry waits (backoff)
    out += d.tick()
    assert not commands(out)
    seen = len(d.outputs)
    for _ in range(50):
        new = d.outputs[seen:]
        seen = len(d.outputs)
        for cmd in commands(new):
            d.ack(cmd.id, C.TIMEOUT, "arrived after its deadline")
        answer_queries(d, new)
        d.tick(dt=10.0)
    assert d.state() == "holding_safe"
    assert "TIMEOUT" in d.statuses()[-1].detail
    assert len({c.id for c in d.commands()}) <= 5  # the cap: 5 attempts


# -- 5. a command still on the arm is never forgotten or sent under another id -----------------
def test_fault05_a_goal_after_an_abort_waits_for_the_aborted_step() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id)  # running on the arm
    assert d.tc(msgs.Abort(id="a1")).code == OK
    busy = d.tc(goal_of(goal_id="g2"))
    assert busy.code == C.BUSY
    assert [c.id for c in d.commands()] == [p1.id]
    answer_queries(d, d.succeed(p1, dt=1.0))  # it ended by itself, before the stop
    answer_queries(d, d.tick(dt=1.0))
    assert differences(d.core.model, world_snapshot(d.truth)) == []
    assert d.tc(goal_of(goal_id="g3")).code == OK


def test_fault05_a_command_with_no_known_outcome_is_resent_under_its_own_id() -> None:
    d = Driver()
    p1 = started(d)  # its reply is lost
    d.arm(False, dt=0.1)
    out = d.arm(True, dt=0.1)
    out += d.tick(dt=0.1)
    answer_queries(d, out)  # the arm is idle and never saw p1
    again = d.commands()[-1]
    assert again.id == p1.id and again.step == p1.step
    assert {c.id for c in d.commands()} == {p1.id}


# -- 6. a restart reads the arm before it sends anything --------------------------------------
@pytest.mark.parametrize("order", [("alive", "start"), ("start", "alive")])
def test_fault06_a_restart_after_a_failure_reads_the_arm_first(
    tmp_path: Path, order: tuple[str, ...]
) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    p1 = started(d)
    d.ack(p1.id)
    d.fail(p1.id, dt=1.0)  # the executive now reads the arm; it is killed before the answer
    before = len(d.outputs)
    d.restart(order)
    d.tick(dt=1.0)
    arm_bound = [o for o in d.outputs[before:] if queries([o]) or commands([o])]
    assert arm_bound and queries(arm_bound[:1]), "a command went out before the state read"
    d.state_reply()
    d.tick(dt=1.0)
    ids = [c.id for c in d.commands()]
    assert len(ids) == len(set(ids)) and len(ids) == 2  # p1, then one new command
    d.close()


def test_a_restart_with_a_step_on_the_arm_sends_nothing_new(tmp_path: Path) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    p1 = started(d)
    d.ack(p1.id)
    answer_queries(d, d.restart(("alive", "start")) + d.tick(dt=1.0), busy=p1.id)
    assert {c.id for c in d.commands()} == {p1.id}
    d.succeed(p1, dt=1.0)
    d.tick(dt=1.0)
    assert len(d.commands()) == 2 and d.commands()[-1].id != p1.id
    d.close()


def test_fault09_a_state_reply_naming_other_modules_is_not_taken_in() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id)
    d.fail(p1.id)
    foreign = world_snapshot(Driver(scenario="exchange-plate-3x3.yaml").truth)
    answer = d.state_reply(world=foreign)
    assert not commands(answer)
    assert d.tc(msgs.Pause(id="p1")).code in (OK, C.INFEASIBLE)
    assert set(differences(d.core.model, world_snapshot(d.truth))) == set()


# -- 12. abort makes the arm safe and says what it holds --------------------------------------
def test_fault12_abort_stops_the_running_step_and_reports_what_the_arm_holds() -> None:
    d = Driver()
    cmd = started(d)
    while not isinstance(cmd.step, msgs.Place):  # run the plan up to its first place
        d.ack(cmd.id)
        d.succeed(cmd, dt=1.0)
        cmd = d.commands()[-1]
    d.ack(cmd.id)
    module = cmd.step.module
    before = len(d.outputs)
    assert d.tc(msgs.Abort(id="a1")).code == OK
    sent = stops(d.outputs[before:])
    assert sent and sent[-1].command == cmd.id
    later = d.tick(dt=60.0)  # the stop is awaited with a deadline too
    assert queries(later) or stops(later)
    answer_queries(d, later, busy=cmd.id)
    answer_queries(d, d.fail(cmd.id, "stopped", dt=1.0))  # halted at a standstill, grasp kept
    answer_queries(d, d.tick(dt=1.0))
    told = [e.message for e in d.events() if module in e.message and "holds" in e.message]
    assert told, [e.message for e in d.events()][-5:]
    assert d.state() == "aborted"
    assert commands(d.outputs[-10:]) == []


# -- 13. presence and queries ------------------------------------------------------------------
def test_fault13_a_short_liveliness_blip_is_not_a_link_loss() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id)
    d.arm(False, dt=0.1)
    answer_queries(d, d.arm(True, dt=0.2), busy=p1.id)
    d.tick(dt=0.5)
    assert "waiting_link" not in [s.state for s in d.statuses()]
    assert "link_lost" not in [e.kind for e in d.events()]
    d.arm(False, dt=0.1)
    d.tick(dt=5.0)  # a loss that lasts is one
    assert d.state() == "waiting_link"


def test_fault13_an_unanswered_command_is_resent_with_its_id() -> None:
    d = Driver()
    p1 = started(d)
    out = d.tick(dt=4.0)  # no reply within the reply timeout
    assert [c.id for c in commands(out)] == [p1.id]


def test_fault13_state_query_errors_are_retried_then_hold_safe() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id)
    d.fail(p1.id)
    err = msgs.encode(msgs.Ack(id=None, code=C.FORMAT_ERROR, message="cannot read the request"))
    seen = 0
    for _ in range(20):
        new, seen = d.outputs[seen:], len(d.outputs)
        for _query in queries(new):
            d.feed("state_error", err)
        d.tick(dt=10.0)
    assert d.state() == "holding_safe"
    assert "cannot read the request" in d.statuses()[-1].detail
    assert len(queries(d.outputs)) <= 8


def test_an_arm_that_never_answers_commands_ends_in_a_safe_hold() -> None:
    d = Driver(step_timeout=10.0)
    started(d)
    for _ in range(300):  # it answers state queries, never a command
        answer_queries(d, d.tick(dt=2.0))
        if d.state() == "holding_safe":
            break
    assert d.state() == "holding_safe" and "no reply" in d.statuses()[-1].detail
    resent = {c.id: sum(1 for x in d.commands() if x.id == c.id) for c in d.commands()}
    assert max(resent.values()) <= 4
