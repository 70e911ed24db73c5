"""What a ground station says to the executive, and what it asks it (msgs/README.md).

Telecommands (`send`) and the two questions the executive answers on request, its current
status (`query_status`) and its onboard recording (`fetch_log`), are Zenoh queries: each gets
one coded reply or none within the timeout. None of them needs the `ground` liveliness token
or a telemetry subscription, so a one-shot command works without a running `oos ground watch`.
"""

from __future__ import annotations

from pathlib import Path

import zenoh

from oos import msgs
from oos.executive.scenario.loader import read_yaml
from oos.msgs import keys
from oos.msgs.plan import describe_step

REPLY_TIMEOUT_S = 10.0


class StationError(Exception):
    """A question the executive did not answer: the message says why."""


class NoReply(StationError):
    """The executive did not answer within the timeout (not running, or no link)."""


class Refused(StationError):
    """The executive answered with an error (no status yet, not recording)."""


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
    session: zenoh.Session, ns: str, tc: msgs.Telecommand, timeout: float = REPLY_TIMEOUT_S
) -> msgs.Ack:
    """Sends a telecommand and returns the executive's coded reply (TIMEOUT if none; an error
    reply keeps its code, its message says it came as an error)."""
    for reply in session.get(
        keys.tc(ns),
        payload=msgs.encode(tc),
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


def query_status(session: zenoh.Session, ns: str, timeout: float = REPLY_TIMEOUT_S) -> msgs.Status:
    """The executive's current status (the one it last published on `tm/status`).

    Raises `NoReply` when nothing answers within `timeout` seconds, `Refused` when the
    executive answers with an error (it has no status yet)."""
    for reply in session.get(keys.exec_status(ns), timeout=timeout):
        if reply.ok is not None:
            return msgs.decode(reply.ok.payload.to_bytes(), msgs.Status)
        if reply.err is not None:
            raise Refused(msgs.decode(reply.err.payload.to_bytes(), msgs.Ack).message)
    raise NoReply(f"no status from the executive within {timeout:g} s")


def fetch_log(session: zenoh.Session, ns: str, timeout: float = REPLY_TIMEOUT_S) -> bytes:
    """What the executive has recorded so far (MCAP bytes; blackouts included).

    Raises `NoReply` when nothing answers, `Refused` when the executive is not recording."""
    for reply in session.get(keys.exec_log(ns), timeout=timeout):
        if reply.ok is not None:
            return reply.ok.payload.to_bytes()
        if reply.err is not None:
            raise Refused(msgs.decode(reply.err.payload.to_bytes(), msgs.Ack).message)
    raise NoReply(f"no recording from the executive within {timeout:g} s")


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
