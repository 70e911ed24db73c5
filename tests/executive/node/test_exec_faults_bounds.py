"""The executive under faults: bounds on what comes in (message sizes, nesting, ids, the
inbox) and on what the ground makes of replies. One test (or a few) per fault, each failing
on the executive before these bounds existed.

Faults: 9 a long goal id or a deeply nested id raised inside a decision; 11 no size limits;
13 the ground read an error reply as TIMEOUT, and the inbox had no bound.
"""

from __future__ import annotations

import json

import pytest
from core_driver import OK, RUNNING, C, Driver, goal_of

from oos import msgs


# -- 9. no input leaves the core stuck or a telecommand unanswered -----------------------------
def _raw_goal(goal_id: object) -> bytes:
    return (
        b'{"schema":"oos.tc/1","kind":"goal","id":' + json.dumps(goal_id).encode() + b","
        b'"placements":[{"module":"M9","cell":[1,2,3]}]}'
    )


def test_fault09_a_long_goal_id_is_answered_and_breaks_nothing() -> None:
    d = Driver()
    d.arm(True)
    for n in (127, 128):
        body = json.loads(msgs.encode(goal_of()))
        body["id"] = "g" * n
        ack = d.tc(json.dumps(body).encode())
        assert ack.code in (C.VALIDATION_ERROR, OK)
        assert all(len(c.id) <= msgs.validate.MAX_ID_LENGTH for c in d.commands())
        if ack.code == OK:
            assert d.tc(msgs.Abort(id=f"a{n}")).code == OK
    assert d.tc(goal_of(goal_id="g2")).code == OK


def test_fault09_a_deeply_nested_id_is_a_format_error() -> None:
    d = Driver()
    payload = _raw_goal("X").replace(b'"X"', b"[" * 1000 + b"]" * 1000)
    assert d.tc(payload).code == C.FORMAT_ERROR
    assert d.tc(msgs.Pause(id="p1")).code == C.INFEASIBLE  # still answering


# -- 11. size limits before any expensive work ------------------------------------------------
def test_fault11_an_oversized_goal_is_refused_by_its_size() -> None:
    d = Driver()
    placements = ",".join(
        f'{{"module":"X{i}","cell":[{i},0,0],"orientation":[0,0,0]}}' for i in range(100_000)
    )
    payload = f'{{"schema":"oos.tc/1","kind":"goal","id":"big","placements":[{placements}]}}'
    ack = d.tc(payload.encode())
    assert ack.code == C.VALIDATION_ERROR and "limit" in ack.message


def test_fault11_a_goal_with_too_many_placements_is_refused() -> None:
    placements = tuple(msgs.Placement(module=f"X{i}", cell=(i, 0, 0)) for i in range(300))
    payload = msgs.encode(msgs.Goal(id="many", placements=placements[:1]))
    body = json.loads(payload)
    body["placements"] = [json.loads(msgs.encode(p)) for p in placements]
    with pytest.raises(msgs.DecodeError) as e:
        msgs.decode_tc(json.dumps(body).encode())
    assert e.value.code == C.VALIDATION_ERROR and "placements" in str(e.value)


def test_fault11_arm_messages_are_bounded() -> None:
    fb = msgs.ArmFeedback(
        id="c1", time=1.0, status=RUNNING, message="x" * 100_000, arm=msgs.ArmState()
    )
    with pytest.raises(msgs.DecodeError) as e:
        msgs.decode(msgs.encode(fb), msgs.ArmFeedback)
    assert e.value.code == C.VALIDATION_ERROR


def test_fault13_the_ground_reports_an_error_reply_with_its_code() -> None:
    import zenoh

    try:
        from oos.ground.station import send
    except ImportError:
        from oos.cli.ground import send  # type: ignore[no-redef]
    from oos.deploy.processes import endpoint, free_port
    from oos.msgs import keys
    from oos.msgs.session import session_config

    port = free_port()
    refusal = msgs.Ack(id="p1", code=C.VALIDATION_ERROR, message="refused as an error reply")

    def answer(q: zenoh.Query) -> None:
        q.reply_err(msgs.encode(refusal))

    with zenoh.open(session_config(listen=[endpoint(port)])) as onboard:
        qable = onboard.declare_queryable(keys.tc(), answer)
        with zenoh.open(session_config(connect=[endpoint(port)])) as ground:
            for _ in range(3):  # until the queryable is known to the ground's session
                ack = send(ground, keys.DEFAULT_NS, msgs.Pause(id="p1"))
                if ack.code != C.TIMEOUT:
                    break
        del qable
    assert ack.code == C.VALIDATION_ERROR and "error reply" in ack.message


def test_fault13_the_decision_inbox_is_bounded() -> None:
    from oos.executive.node.inbox import Inbox

    refused: list[str] = []
    inbox = Inbox(limit=10, refuse=lambda kind, value: refused.append(kind))
    for i in range(50):
        inbox.put("feedback", i)
        inbox.put("tc", i)
    inbox.put("alive", ("oos/servicer1/alive/arm-worker", False))
    items = []
    while (item := inbox.get(0.0)) is not None:
        items.append(item)
    assert len(items) <= 11
    assert ("alive", ("oos/servicer1/alive/arm-worker", False)) in items  # never dropped
    assert refused.count("tc") + sum(1 for k, _ in items if k == "tc") == 50  # all answered
