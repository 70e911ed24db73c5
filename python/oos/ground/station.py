"""What a ground station says to the executive, and what it asks it (msgs/README.md).

Telecommands (`send`) and the two questions the executive answers on request, its current
status (`query_status`) and its onboard recording (`fetch_log`), are Zenoh queries: each gets
one coded reply or none within the timeout. None of them needs the `ground` liveliness token
or a telemetry subscription, so a one-shot command works without a running `oos ground watch`.

Each takes the station's `Signer` (`oos.security`): every telecommand and query goes out
signed for the namespace it is sent to, with a sequence number the signer has put on disk
first. Without a signer they go out unsigned (`oos.tc/1`, an empty query), which only an
executive run `--insecure` accepts.
"""

from __future__ import annotations

import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import msgspec
import zenoh

from oos import msgs
from oos.executive.scenario.loader import read_yaml
from oos.msgs import keys
from oos.msgs.plan import describe_step
from oos.msgs.tc import TC_SCHEMA_UNSIGNED

if TYPE_CHECKING:
    from oos.security import Signer

REPLY_TIMEOUT_S = 10.0


class StationError(Exception):
    """A question the executive did not answer: the message says why."""


class NoReply(StationError):
    """The executive did not answer within the timeout (not running, or no link)."""


class Refused(StationError):
    """The executive answered with an error (no status yet, not recording, a refused
    signature): `code` is its reply code."""

    def __init__(self, message: str, code: msgs.ReplyCode = msgs.ReplyCode.EXECUTION_ERROR):
        super().__init__(message)
        self.code = code


def tc_payload(tc: msgs.Telecommand, ns: str, signer: Signer | None) -> bytes:
    """The wire form of `tc` for `ns`: signed (`oos.tc/2`), or without a signer unsigned
    (`oos.tc/1`)."""
    if signer is None:
        return msgs.encode(msgspec.structs.replace(tc, schema=TC_SCHEMA_UNSIGNED, auth=None))
    return signer.sign_bytes(msgspec.structs.replace(tc, auth=None), ns)


def query_payload(kind: Literal["status", "fetch-log"], ns: str, signer: Signer | None) -> bytes:
    """The payload of a `status` or `fetch-log` query: signed, or empty without a signer."""
    if signer is None:
        return b""
    query = msgs.Query(kind=kind, id=f"{kind}-{uuid.uuid4().hex[:8]}", sender="ground")
    return signer.sign_bytes(query, ns)


def load_goal(path: Path, goal_id: str) -> msgs.Goal:
    """A Goal telecommand from a YAML file (`goal:` list, as in a scenario); names the entry."""
    raw = read_yaml(path, ValueError)
    items = raw.get("goal") if isinstance(raw, dict) else raw
    if not isinstance(items, list) or not items:
        raise ValueError(f"{path}: goal: expected a non-empty list of placements")
    placements = []
    for i, g in enumerate(items):
        try:
            placements.append(
                msgs.Placement(
                    module=g["module"],
                    cell=tuple(g["cell"]),
                    orientation=tuple(g.get("orientation", (0, 0, 0))),
                )
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}: goal[{i}]: {e}") from e
    return msgs.Goal(id=goal_id, sender="ground", placements=tuple(placements))


def send(
    session: zenoh.Session,
    ns: str,
    tc: msgs.Telecommand,
    timeout: float = REPLY_TIMEOUT_S,
    signer: Signer | None = None,
) -> msgs.Ack:
    """Sends a telecommand (signed with `signer`) and returns the executive's coded reply
    (TIMEOUT if none; an error reply keeps its code, its message says it came as an error)."""
    for reply in session.get(
        keys.tc(ns),
        payload=tc_payload(tc, ns, signer),
        timeout=timeout,
        congestion_control=zenoh.CongestionControl.BLOCK,
    ):
        if reply.ok is not None:
            return msgs.decode(reply.ok.payload.to_bytes(), msgs.Ack)
        if reply.err is not None:
            return _error_reply(tc, reply.err.payload.to_bytes())
    return msgs.Ack(id=tc.id, code=msgs.ReplyCode.TIMEOUT, message="no reply from the executive")


def _error_reply(tc: msgs.Telecommand, data: bytes) -> msgs.Ack:
    """An error reply as an Ack: its own code when it carries an Ack, else EXECUTION_ERROR."""
    try:
        ack = msgs.decode(data, msgs.Ack)
    except msgs.DecodeError:
        text = data[:200].decode(errors="replace")
        return msgs.Ack(
            id=tc.id, code=msgs.ReplyCode.EXECUTION_ERROR, message=f"error reply: {text}"
        )
    code = msgs.ReplyCode.EXECUTION_ERROR if ack.code == msgs.ReplyCode.OK else ack.code
    return msgs.Ack(id=tc.id, code=code, message=f"error reply: {ack.message}")


def query_status(
    session: zenoh.Session,
    ns: str,
    timeout: float = REPLY_TIMEOUT_S,
    signer: Signer | None = None,
) -> msgs.Status:
    """The executive's current status (the one it last published on `tm/status`).

    Raises `NoReply` when nothing answers within `timeout` seconds, `Refused` when the
    executive answers with an error (no status yet, the query refused)."""
    payload = query_payload("status", ns, signer)
    for reply in session.get(keys.exec_status(ns), payload=payload, timeout=timeout):
        if reply.ok is not None:
            return msgs.decode(reply.ok.payload.to_bytes(), msgs.Status)
        if reply.err is not None:
            raise _refused(reply.err.payload.to_bytes())
    raise NoReply(f"no status from the executive within {timeout:g} s")


def fetch_log(
    session: zenoh.Session,
    ns: str,
    timeout: float = REPLY_TIMEOUT_S,
    signer: Signer | None = None,
) -> bytes:
    """What the executive has recorded so far (MCAP bytes; blackouts included).

    Raises `NoReply` when nothing answers, `Refused` when the executive is not recording
    or refuses the query."""
    payload = query_payload("fetch-log", ns, signer)
    for reply in session.get(keys.exec_log(ns), payload=payload, timeout=timeout):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
        if reply.err is not None:
            raise _refused(reply.err.payload.to_bytes())
    raise NoReply(f"no recording from the executive within {timeout:g} s")


def _refused(data: bytes) -> Refused:
    """The `Refused` of an error reply: `CODE: message` from its Ack."""
    try:
        ack = msgs.decode(data, msgs.Ack)
    except msgs.DecodeError:
        return Refused(f"error reply: {data[:200].decode(errors='replace')}")
    return Refused(f"{ack.code}: {ack.message}" if ack.message else str(ack.code), ack.code)


def describe_status(st: msgs.Status) -> str:
    """One line a person reads: state, goal, step, replans, links, detail."""
    links = " ".join(f"{k}:{v}" for k, v in sorted(st.links.items()))
    step = ""
    if st.current_step is not None:
        step = f" next {describe_step(st.current_step)}"
    return (
        f"[{st.state}] goal {st.goal_id or '-'} step {st.step_index}/{st.step_total}{step} "
        f"replans {st.replans} links {links}" + (f" ({st.detail})" if st.detail else "")
    )
