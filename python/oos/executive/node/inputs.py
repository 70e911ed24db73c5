"""The executive's inputs as records, and the one function that feeds them to the core.

The node turns what arrives on Zenoh into `Input`s, records them (`oos exec --record`), and
hands them to `feed`; `oos replay --verify` reads the same records back and hands them to
`feed` again. One function for both is what makes the replayed decisions comparable.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from typing import Any

import msgspec

from oos import msgs
from oos.executive.node.core import ExecutiveCore, Output

log = logging.getLogger("oos.exec")

KINDS = ("tc", "feedback", "ack", "state", "state_error", "alive", "tick", "start", "fault")


@dataclass(frozen=True)
class Input:
    """One input: its kind (KINDS), the time the core handled it, and its bytes.

    Every payload is JSON: the wire message itself for `tc`, `feedback` and `state`; the
    arm's error reply (an `Ack`) for `state_error`; `{"command": id, "ack": Ack}` for `ack`
    (replies to commands and to stops); `{"node": name, "up": bool}` for `alive`;
    `{"restored": bool, "notes": [text], "auth": snapshot}` (or `{}`; `auth` only with
    authentication) for `start`; `{"reason": text}` for `fault`; `{}` for `tick`.
    """

    kind: str
    time: float
    payload: bytes


def feed(core: ExecutiveCore, item: Input) -> tuple[list[Output], msgs.Ack | None]:
    """Hands one input to the core: its outputs, and for a telecommand the coded reply.

    A malformed telecommand gets its decoding error's code (before the core sees it). A
    malformed arm message is dropped: the core's deadlines cover what it would have said. An
    exception inside a decision holds the executive safe (and the telecommand that caused it
    is answered EXECUTION_ERROR): no input leaves the core stuck or a request unanswered.
    """
    now, data = item.time, item.payload
    if item.kind == "tc":
        try:
            tc = msgs.decode_tc(data)
        except msgs.DecodeError as e:
            return [], msgs.Ack(id=e.id, code=e.code, message=str(e))
        try:
            ack, out = core.on_telecommand(tc, now)
        except Exception as e:  # a bug: answer, hold safe, keep serving
            log.exception("telecommand %s", tc.id)
            refusal = msgs.Ack(id=tc.id, code=msgs.ReplyCode.EXECUTION_ERROR, message=repr(e))
            return _fault(core, f"internal error on telecommand {tc.id}: {e!r}", now), refusal
        return out, ack
    if item.kind not in KINDS:
        raise ValueError(f"unknown input kind {item.kind!r}")
    try:
        value = _decode(item.kind, data)
    except (msgs.DecodeError, msgspec.MsgspecError, ValueError, KeyError, TypeError):
        return [], None  # a malformed arm message: as if it was lost
    try:
        return _hand(core, item.kind, now, value), None
    except Exception as e:  # a bug: hold safe, keep serving
        log.exception("%s input", item.kind)
        return _fault(core, f"internal error on a {item.kind} input: {e!r}", now), None


def _fault(core: ExecutiveCore, reason: str, now: float) -> list[Output]:
    """Holds the core safe after a decision raised (if even that raises: nothing more)."""
    try:
        return core.on_fault(reason, now)
    except Exception:
        log.exception("holding safe")
        return []


def _decode(kind: str, data: bytes) -> object:
    """The payload of a non-telecommand input, decoded and checked."""
    if kind == "feedback":
        return msgs.decode(data, msgs.ArmFeedback)
    if kind == "ack":
        wrapped = msgspec.json.decode(data, type=_AckInput)
        return wrapped.command, msgs.decode(wrapped.ack, msgs.Ack)
    if kind == "state":
        return msgs.decode(data, msgs.StateReply)
    if kind == "state_error":
        try:
            return msgs.decode(data, msgs.Ack)
        except msgs.DecodeError as e:
            return msgs.Ack(id=None, code=e.code, message=f"unreadable error reply: {e.detail}")
    if kind == "alive":
        link = json.loads(data)
        return str(link["node"]), bool(link["up"])
    if kind == "start":
        return tuple(str(n) for n in json.loads(data or b"{}").get("notes", []))
    if kind == "fault":
        return str(json.loads(data)["reason"])
    return None


def _hand(core: ExecutiveCore, kind: str, now: float, value: Any) -> list[Output]:
    """Hands a decoded input to the core."""
    if kind == "tick":
        return core.on_tick(now)
    if kind == "feedback":
        return core.on_feedback(value, now)
    if kind == "ack":
        return core.on_ack(value[0], value[1], now)
    if kind == "state":
        return core.on_arm_state(value, now)
    if kind == "state_error":
        return core.on_state_error(value, now)
    if kind == "alive":
        return core.on_link(value[0], value[1], now)
    if kind == "start":
        return core.on_start(now, value)
    return core.on_fault(value, now)


class _AckInput(msgspec.Struct):
    """An `ack` input: the command it answers and the arm's Ack, kept raw for msgs.decode."""

    command: str
    ack: msgspec.Raw


def ack_input(now: float, command_id: str, ack_payload: bytes) -> Input:
    """The input for the arm's reply to command (or stop) `command_id`."""
    body = b'{"command":' + json.dumps(command_id).encode() + b',"ack":' + ack_payload + b"}"
    return Input("ack", now, body)


def alive_input(now: float, node: str, up: bool) -> Input:
    """The input for a liveliness change of `node`."""
    return Input("alive", now, json.dumps({"node": node, "up": up}).encode())


def start_input(
    now: float, restored: bool, notes: tuple[str, ...] = (), auth: dict[str, Any] | None = None
) -> Input:
    """The input for the executive's start: whether it resumed a state file, what it found
    on disk (a damaged or foreign state file set aside), and, with authentication, the
    gate's snapshot (`tc_auth.TcGate.snapshot`: mode, SAs, windows) for a replay."""
    body: dict[str, Any] = {"restored": restored, "notes": list(notes)}
    if auth is not None:
        body["auth"] = auth
    return Input("start", now, json.dumps(body).encode())


def fault_input(now: float, reason: str) -> Input:
    """The input for a fault of the executive itself (its state file cannot be written)."""
    return Input("fault", now, json.dumps({"reason": reason}).encode())
