"""Bad payloads fail with one `DecodeError`, the right reply code, and the field named.

FORMAT_ERROR: not JSON, wrong JSON types, unknown or missing fields, unknown tags or enum
words. VALIDATION_ERROR: right types, values out of range (msgs.validate).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest

from oos.msgs import (
    MESSAGE_TYPES,
    DecodeError,
    FieldError,
    Goal,
    Pick,
    Placement,
    ReplyCode,
    ServicerPose,
    decode,
    decode_tc,
    encode,
)
from oos.msgs.examples import examples

FORMAT = ReplyCode.FORMAT_ERROR
VALIDATION = ReplyCode.VALIDATION_ERROR
DecodeFails = Callable[[bytes, object, ReplyCode, str], DecodeError]


def _wire(name: str, index: int, change: Callable[[dict[str, Any]], object]) -> bytes:
    """The JSON of example `index` of `name`, with `change` applied to its dict."""
    doc = json.loads(encode(examples()[name][index]))
    change(doc)
    return json.dumps(doc).encode()


def _set(path: str, value: object) -> Callable[[dict[str, Any]], None]:
    """A change that sets `a.b.0.c` (dots, list indices as numbers) to `value`."""

    def change(doc: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = doc
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value

    return change


def _drop(key: str) -> Callable[[dict[str, Any]], None]:
    return lambda doc: doc.pop(key)


# (name of the type in MESSAGE_TYPES, example index, change, code, JSON path)
CASES: list[tuple[str, int, Callable[[dict[str, Any]], object], ReplyCode, str]] = [
    # FORMAT_ERROR: types, fields, tags, enum words
    ("tc", 1, _set("id", 5), FORMAT, "$.id"),
    ("tc", 1, _set("extra", 1), FORMAT, "$.extra"),
    ("tc", 0, _set("placements.0.colour", "red"), FORMAT, "$.placements[0].colour"),
    ("tc", 1, _drop("id"), FORMAT, "$.id"),
    ("tc", 1, _drop("schema"), FORMAT, "$.schema"),
    ("tc", 0, _drop("placements"), FORMAT, "$.placements"),
    ("tc", 1, _set("schema", 1), FORMAT, "$.schema"),
    ("tc", 1, _set("kind", "launch"), FORMAT, "$.kind"),
    ("tc", 1, _drop("kind"), FORMAT, "$.kind"),
    ("tc", 0, _set("placements.0.cell", [1, "2", 3]), FORMAT, "$.placements[0].cell[1]"),
    ("tc", 0, _set("placements.0.orientation", [0, 0, 90.0]), FORMAT,
     "$.placements[0].orientation[2]"),
    ("tc", 0, _set("placements", {"module": "M1"}), FORMAT, "$.placements"),
    ("arm_cmd", 1, _set("step.op", "teleport"), FORMAT, "$.step.op"),
    ("arm_cmd", 1, _set("deadline", "soon"), FORMAT, "$.deadline"),
    ("arm_feedback", 0, _set("status", "runing"), FORMAT, "$.status"),
    ("ack", 0, _set("code", "FINE"), FORMAT, "$.code"),
    ("tm_status", 0, _set("links.worker", "flaky"), FORMAT, "$.links[...]"),
    ("tm_world", 0, _set("world.faults.0.kind", "rust"), FORMAT, "$.world.faults[0].kind"),
    # VALIDATION_ERROR: ranges and consistency
    ("tc", 1, _set("schema", "oos.tc/3"), VALIDATION, "$.schema"),
    ("tm_status", 0, _set("schema", "oos.tc/1"), VALIDATION, "$.schema"),
    ("tc", 0, _set("placements.0.cell", [1, 2]), VALIDATION, "$.placements[0].cell"),
    ("tc", 0, _set("placements.0.cell", [1, 2, 3, 4]), VALIDATION, "$.placements[0].cell"),
    ("tc", 0, _set("placements.0.orientation", [0, 45, 0]), VALIDATION,
     "$.placements[0].orientation"),
    ("tc", 0, _set("placements.0.orientation", [0, 0, 450]), VALIDATION,
     "$.placements[0].orientation"),
    ("tc", 0, _set("placements.0.module", ""), VALIDATION, "$.placements[0].module"),
    ("tc", 0, _set("placements", []), VALIDATION, "$.placements"),
    ("tc", 1, _set("id", ""), VALIDATION, "$.id"),
    ("tc", 1, _set("id", " c1"), VALIDATION, "$.id"),
    ("tc", 1, _set("id", "c" * 129), VALIDATION, "$.id"),
    ("tc", 1, _set("sender", ""), VALIDATION, "$.sender"),
    ("ack", 0, _set("id", None), VALIDATION, "$.id"),
    ("ack", 2, _set("feedback.id", "exec-9"), VALIDATION, "$.feedback"),
    ("arm_cmd", 0, _set("step.pose.offset", [0, 2, 0]), VALIDATION, "$.step.pose.offset"),
    ("arm_cmd", 0, _set("step.pose.orientation", -1), VALIDATION, "$.step.pose.orientation"),
    ("arm_cmd", 1, _set("step.face", "+w"), VALIDATION, "$.step.face"),
    ("arm_cmd", 1, _set("step.face", "tool"), VALIDATION, "$.step.face"),
    ("arm_cmd", 2, _set("step.b", ["M1", "+x"]), VALIDATION, "$.step.a"),
    ("arm_cmd", 2, _set("step.b", ["M1"]), VALIDATION, "$.step.a"),
    ("arm_cmd", 3, _set("step.cell", [0, 0]), VALIDATION, "$.step.cell"),
    ("arm_cmd", 3, _set("step.cell", [10**30, 0, 0]), VALIDATION, "$.step.cell"),
    ("arm_cmd", 3, _set("step.cell", [0, -4097, 0]), VALIDATION, "$.step.cell"),
    ("arm_cmd", 0, _set("deadline", -1.0), VALIDATION, "$.deadline"),
    ("arm_feedback", 0, _set("progress", 1.5), VALIDATION, "$.progress"),
    ("arm_feedback", 0, _set("progress", -0.1), VALIDATION, "$.progress"),
    ("arm_feedback", 2, _set("code", "OK"), VALIDATION, "$.code"),
    ("arm_feedback", 1, _set("code", "TIMEOUT"), VALIDATION, "$.code"),
    ("arm_feedback", 0, _set("fault", {"kind": "ungraspable_face", "face": ["M1", "-y"]}),
     VALIDATION, "$.fault"),
    ("arm_feedback", 1, _set("arm.grasped", ["M1", "up"]), VALIDATION, "$.arm.grasped"),
    ("tm_status", 0, _set("step_index", 7), VALIDATION, "$.step_index"),
    ("tm_status", 0, _set("seq", -1), VALIDATION, "$.seq"),
    ("tm_event", 0, _set("kind", "Step Failed"), VALIDATION, "$.kind"),
    ("tm_world", 0, _set("world.modules.1.id", "M0"), VALIDATION, "$.world.modules"),
    ("tm_world", 0, _set("world.modules.1.cell", [0, 0, 0]), VALIDATION, "$.world.modules"),
    ("tm_world", 0, _set("world.modules.1.payload", {"top": "antenna"}), VALIDATION,
     "$.world.modules[1].payload"),
    ("tm_world", 0, _set("world.locks.0", [["M0", "+x"]]), VALIDATION, "$.world.locks"),
    ("tm_world", 0, _set("world.anchor", ""), VALIDATION, "$.world.anchor"),
    ("arm_state", 0, _set("arm.grasped", None), VALIDATION, "$.arm"),
    ("tm_plan", 0, _set("planner.time_ms", -1), VALIDATION, "$.planner.time_ms"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("name", "index", "change", "code", "field"),
    CASES,
    ids=[f"{c[3].name}-{c[0]}-{c[4]}" for c in CASES],
)
def test_bad_field(
    name: str,
    index: int,
    change: Callable[[dict[str, Any]], object],
    code: ReplyCode,
    field: str,
    decode_fails: DecodeFails,
) -> None:
    decode_fails(_wire(name, index, change), MESSAGE_TYPES[name], code, field)


@pytest.mark.parametrize(
    "data", [b"", b"not json", b'{"kind": "pause",', b"\xff\xfe", b"{'kind': 'pause'}"]
)
def test_malformed_json_is_a_format_error(data: bytes) -> None:
    with pytest.raises(DecodeError) as info:
        decode(data, MESSAGE_TYPES["tc"])
    assert info.value.code is FORMAT
    assert info.value.field == "$"
    assert "malformed JSON" in str(info.value)


@pytest.mark.parametrize("data", [b"[]", b"42", b"null", b'"pause"'])
def test_not_an_object_is_a_format_error(data: bytes) -> None:
    with pytest.raises(DecodeError) as info:
        decode(data, MESSAGE_TYPES["tc"])
    assert info.value.code is FORMAT
    assert "object" in str(info.value)


def test_decode_error_is_a_value_error_with_a_readable_message(decode_fails: DecodeFails) -> None:
    err = decode_fails(
        _wire("tc", 0, _set("placements.0.orientation", [0, 45, 0])),
        MESSAGE_TYPES["tc"],
        VALIDATION,
        "$.placements[0].orientation",
    )
    assert isinstance(err, ValueError)
    assert str(err) == (
        "VALIDATION_ERROR: `orientation` angles must be multiples of 90 degrees in -360..360, "
        "got [0, 45, 0] (at $.placements[0].orientation)"
    )


def test_building_an_invalid_message_in_python_fails_too() -> None:
    """The same checks guard senders: the executive cannot publish what it would reject."""
    with pytest.raises(FieldError, match="`cell` must have 3 integers"):
        Placement(module="M1", cell=(1, 2))
    with pytest.raises(FieldError, match="`orientation`"):
        Placement(module="M1", cell=(1, 2, 3), orientation=(0, 10, 0))
    with pytest.raises(FieldError, match="`face`"):
        Pick(arm="worker", module="M1", face="top")
    with pytest.raises(FieldError, match="`schema` is an unknown schema version"):
        Goal(schema="oos.tc/0", id="g", placements=(Placement(module="M1", cell=(0, 0, 0)),))
    with pytest.raises(FieldError, match="`offset`"):
        ServicerPose(cell=(0, 0, 0), offset=(1, 1))
    with pytest.raises(ValueError, match="`joints` must be finite"):
        Pick(arm="worker", module="M1", face="-y", joints=(float("nan"),))


def test_error_keeps_the_request_id_for_the_ack() -> None:
    """A refusal can name the command it refuses whenever the id itself was readable."""
    with pytest.raises(DecodeError) as info:
        decode(_wire("tc", 1, _set("schema", "oos.tc/9")), MESSAGE_TYPES["tc"])
    assert info.value.id == "gs-002"
    with pytest.raises(DecodeError) as info:
        decode(_wire("tc", 1, _drop("schema")), MESSAGE_TYPES["tc"])
    assert info.value.id == "gs-002"
    with pytest.raises(DecodeError) as info:
        decode(_wire("tc", 1, _set("id", 7)), MESSAGE_TYPES["tc"])
    assert info.value.id is None
    with pytest.raises(DecodeError) as info:
        decode(b"{oops", MESSAGE_TYPES["tc"])
    assert info.value.id is None


@pytest.mark.parametrize(
    "command",
    [
        {"schema": "x" * 50_000, "kind": "abort", "id": "a"},
        {"schema": "oos.tc/2", "kind": "abort", "id": "a", "y" * 50_000: 1},
    ],
    ids=["huge-schema", "huge-unknown-field"],
)
def test_a_refusal_quoting_a_huge_value_stays_small(command: dict[str, Any]) -> None:
    """The reason goes back in an Ack (16 KiB at most), so a quoted value is cut."""
    with pytest.raises(DecodeError) as caught:
        decode_tc(json.dumps(command).encode())
    assert len(str(caught.value)) < 1000 and "characters)" in str(caught.value)
