"""The executive's inputs as records, and the one function that feeds them to the core.

The node turns what arrives on Zenoh into `Input`s, records them (`oos exec --record`), and
hands them to `feed`; `oos replay --verify` reads the same records back and hands them to
`feed` again. One function for both is what makes the replayed decisions comparable.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import msgspec

from oos import msgs
from oos.executive.node.core import ExecutiveCore, Output

KINDS = ("tc", "feedback", "ack", "state", "alive", "tick", "start")


@dataclass(frozen=True)
class Input:
    """One input: its kind (KINDS), the time the core handled it, and its bytes.

    Every payload is JSON: the wire message itself for `tc`, `feedback` and `state`;
    `{"command": id, "ack": Ack}` for `ack`; `{"node": name, "up": bool}` for `alive`;
    `{}` for `tick` and `start`.
    """

    kind: str
    time: float
    payload: bytes


def feed(core: ExecutiveCore, item: Input) -> tuple[list[Output], msgs.Ack | None]:
    """Hands one input to the core: its outputs, and for a telecommand the coded reply.

    Malformed telecommands get their decoding error's code; other malformed inputs are
    dropped (the arm's messages are checked by the arm; a bad one changes nothing here).
    """
    now, data = item.time, item.payload
    if item.kind == "tc":
        try:
            tc = msgs.decode_tc(data)
        except msgs.DecodeError as e:
            return [], msgs.Ack(id=e.id, code=e.code, message=str(e))
        ack, out = core.on_telecommand(tc, now)
        return out, ack
    if item.kind == "tick":
        return core.on_tick(now), None
    if item.kind == "start":
        return core.on_start(now), None
    if item.kind == "alive":
        link = json.loads(data)
        return core.on_link(str(link["node"]), bool(link["up"]), now), None
    try:
        if item.kind == "feedback":
            return core.on_feedback(msgs.decode(data, msgs.ArmFeedback), now), None
        if item.kind == "ack":
            wrapped = msgspec.json.decode(data, type=_AckInput)
            return core.on_ack(wrapped.command, msgs.decode(wrapped.ack, msgs.Ack), now), None
        if item.kind == "state":
            return core.on_arm_state(msgs.decode(data, msgs.StateReply), now), None
    except msgs.DecodeError:
        return [], None
    raise ValueError(f"unknown input kind {item.kind!r}")


class _AckInput(msgspec.Struct):
    """An `ack` input: the command it answers and the arm's Ack, kept raw for msgs.decode."""

    command: str
    ack: msgspec.Raw


def ack_input(now: float, command_id: str, ack_payload: bytes) -> Input:
    """The input for the arm's reply to command `command_id`."""
    body = b'{"command":' + json.dumps(command_id).encode() + b',"ack":' + ack_payload + b"}"
    return Input("ack", now, body)


def alive_input(now: float, node: str, up: bool) -> Input:
    """The input for a liveliness change of `node`."""
    return Input("alive", now, json.dumps({"node": node, "up": up}).encode())
