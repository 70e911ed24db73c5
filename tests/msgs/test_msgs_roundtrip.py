"""Every message survives encode -> decode unchanged, and the wire looks as documented."""

from __future__ import annotations

import json

import msgspec
import pytest

from oos.msgs import (
    MESSAGE_TYPES,
    Ack,
    ArmFeedback,
    DecodeError,
    Goal,
    Message,
    Pause,
    Plan,
    ReplyCode,
    StateRequest,
    decode,
    decode_tc,
    encode,
)
from oos.msgs.examples import examples

CASES = [(name, msg) for name, msgs in examples().items() for msg in msgs]


def _id(case: tuple[str, Message]) -> str:
    name, msg = case
    tag = msgspec.structs.asdict(msg).get("kind") or type(msg).__name__
    return f"{name}-{tag}"


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_round_trip(case: tuple[str, Message]) -> None:
    name, msg = case
    data = encode(msg)
    assert decode(data, MESSAGE_TYPES[name]) == msg
    assert encode(decode(data, MESSAGE_TYPES[name])) == data


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_every_message_carries_its_schema_version(case: tuple[str, Message]) -> None:
    _, msg = case
    wire = json.loads(encode(msg))
    assert wire["schema"] == type(msg).SCHEMA
    family, _, major = wire["schema"].partition("/")
    assert family.startswith("oos.")
    assert major.isdigit() and int(major) >= 1


def test_examples_cover_every_type_kind_op_and_fault() -> None:
    assert set(examples()) == set(MESSAGE_TYPES)
    text = b"".join(encode(m) for _, m in CASES)
    for kind in ("goal", "pause", "resume", "abort", "jammed_lock", "ungraspable_face"):
        assert f'"kind":"{kind}"'.encode() in text
    for op in ("position_servicer", "pick", "unlock", "place", "lock"):
        assert f'"op":"{op}"'.encode() in text


def test_telecommands_are_told_apart_by_kind() -> None:
    goal, pause, resume, abort = examples()["tc"]
    for msg in (goal, pause, resume, abort):
        assert decode_tc(encode(msg)) == msg
    assert json.loads(encode(pause)) == {
        "kind": "pause",
        "schema": "oos.tc/2",
        "id": "gs-002",
        "sender": "ground-1",
        "auth": {"spi": 1, "seq": 1797000000000001, "mac": pause.auth.mac if pause.auth else ""},
    }
    assert isinstance(
        decode_tc(
            b'{"kind":"goal","schema":"oos.tc/1","id":"g","placements":'
            b'[{"module":"M1","cell":[0,0,1]}]}'
        ),
        Goal,
    )


def test_optional_fields_may_be_left_out_on_the_wire() -> None:
    assert decode_tc(b'{"kind":"pause","schema":"oos.tc/2","id":"c1"}') == Pause(id="c1")


def test_the_unsigned_version_is_read_without_auth_only() -> None:
    """`oos.tc/1` decodes (for an executive run --insecure), but never with an `auth`."""
    unsigned = decode_tc(b'{"kind":"pause","schema":"oos.tc/1","id":"c1"}')
    assert unsigned == Pause(schema="oos.tc/1", id="c1")
    signed_v1 = (
        b'{"kind":"pause","schema":"oos.tc/1","id":"c1","auth":{"spi":1,"seq":1,"mac":"'
        + b"0" * 64
        + b'"}}'
    )
    with pytest.raises(DecodeError) as info:
        decode_tc(signed_v1)
    assert info.value.code == ReplyCode.VALIDATION_ERROR and "auth" in info.value.field
    assert decode(b'{"schema":"oos.arm.state_request/2"}', StateRequest) == StateRequest()


PLAN_EXAMPLE = b"""
{"schema": "oos.plan/1", "scenario": "stack-10-move-3",
 "planner": {"time_ms": 0.41, "expansions": 57},
 "steps": [
  {"op": "position_servicer", "pose": {"cell": [1, -1, 0], "offset": [0, 1, 0], "orientation": 0}},
  {"op": "pick", "arm": "worker", "module": "M1", "face": "-y", "joints": [0.1, 0.4, 0, 1.2, 0, 0.3, 0]},
  {"op": "unlock", "a": ["M1", "-x"], "b": ["M0", "+x"]},
  {"op": "place", "arm": "worker", "module": "M1", "cell": [-1, 0, 0], "orientation": [0, 0, 0], "joints": [0.2, 0.1]},
  {"op": "lock", "a": ["M1", "+x"], "b": ["M0", "-x"]},
  {"op": "unlock", "a": ["worker", "tool"], "b": ["M1", "-y"]}]}
"""  # noqa: E501  (kept exactly as docs/domain.md#files prints it)


def test_the_domain_doc_plan_example_decodes() -> None:
    plan = decode(PLAN_EXAMPLE, Plan)
    assert [type(s).__name__ for s in plan.steps] == [
        "PositionServicer", "Pick", "Unlock", "Place", "Lock", "Unlock",
    ]  # fmt: skip
    assert plan.goal_id is None and plan.seq is None
    assert plan.planner.expansions == 57


def test_replayed_ack_carries_the_earlier_feedback() -> None:
    ack = next(a for a in examples()["ack"] if isinstance(a, Ack) and a.feedback)
    assert ack.code is ReplyCode.REPLAYED and not ack.ok
    again = decode(encode(ack), Ack)
    assert isinstance(again.feedback, ArmFeedback) and again.feedback.terminal


def test_messages_are_frozen_values() -> None:
    msg = Pause(id="c1")
    with pytest.raises(AttributeError):
        msg.id = "c2"  # type: ignore[misc]
    assert msg == Pause(id="c1") and hash(msg) == hash(Pause(id="c1"))


def test_accepts_bytes_like_payloads() -> None:
    data = encode(Pause(id="c1"))
    assert decode_tc(bytearray(data)) == decode_tc(memoryview(data)) == Pause(id="c1")
