"""The executive as a Zenoh node: moves bytes between Zenoh and `ExecutiveCore`.

One thread makes every decision: Zenoh callbacks only put what arrived in a bounded inbox
(`inbox`; they never block), and the loop takes items in order, hands them to the `Decider`
(record, decide, persist, queue telemetry) with the time they are handled, and carries out
the commands, stops and state queries. Telemetry goes out from the telemetry buffer's own
thread. The loop feeds a tick whenever the core has something due (`ExecutiveCore.wake_at`).

The executive's clock is wall time read once at start, advanced by the monotonic clock: it
reads like UNIX time in telemetry and recordings but never jumps, so deadlines measured on
it survive a clock step. Session settings come from `msgs.session` like every other node.
"""

from __future__ import annotations

import logging
import signal
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

import zenoh

from oos import msgs
from oos.executive.node.arm_link import ArmLink
from oos.executive.node.core import Dispatch, ExecutiveCore, Output, QueryArmState, StopArm
from oos.executive.node.core_state import ARM, ARM_NODE, GROUND_NODE
from oos.executive.node.decider import STATE_QUERY_TOPIC, Decider, Recorder, output_record
from oos.executive.node.inbox import Inbox
from oos.executive.node.inputs import Input, ack_input, alive_input, fault_input
from oos.executive.node.machine import Timing
from oos.executive.node.tc_auth import ON_LOG, ON_STATUS, TcGate
from oos.executive.node.telemetry import TelemetryBuffer
from oos.msgs import keys

__all__ = ["STATE_QUERY_TOPIC", "ExecutiveNode", "Recorder", "output_record", "run_executive"]

log = logging.getLogger("oos.exec")
TICK_S = 0.25
"""Longest the loop sleeps: an upper bound on how late a due tick can be."""
QUERY_TIMEOUT_S = Timing().reply_timeout
"""Zenoh timeout of every query to the arm: the core resends a command only once its first
query has ended."""
INBOX_LIMIT = 1000


class Clock:
    """Wall time at start plus monotonic time since (see the module docstring), in whole
    microseconds: a recording stores it exactly (`recording.onboard.log_ns`)."""

    def __init__(self) -> None:
        self._wall0, self._mono0 = time.time(), time.monotonic()

    def __call__(self) -> float:
        return round(self._wall0 + (time.monotonic() - self._mono0), 6)


class ExecutiveNode:
    """The executive's I/O around one `ExecutiveCore`."""

    def __init__(
        self,
        session: zenoh.Session,
        ns: str,
        core: ExecutiveCore,
        state_db: Path | None,
        lease_s: float,
        recorder: Recorder | None = None,
        gate: TcGate | None = None,
        arm_link: ArmLink | None = None,
    ) -> None:
        self.session = session
        self.ns = ns
        self.core = core
        self.clock = Clock()
        self.stopping = threading.Event()
        self.inbox = Inbox(INBOX_LIMIT, refuse=self._overloaded)
        self._publishers = {
            k: session.declare_publisher(k, congestion_control=zenoh.CongestionControl.BLOCK)
            for k in (keys.tm_status(ns), keys.tm_plan(ns), keys.tm_event(ns), keys.tm_world(ns))
        }
        self.telemetry = TelemetryBuffer(lambda k, p: self._publishers[k].put(p), lease_s)
        self.decider = Decider(core, state_db, self.telemetry, recorder, ns, gate)
        self.arm_link = arm_link or ArmLink(None, ns)
        self._signing_fault = False
        self.recorder = recorder
        self._last_status: bytes | None = None  # the answer to a status query

    # -- Zenoh side: callbacks only enqueue ----------------------------------------------
    def declare(self) -> list[Any]:
        """Declares the node's Zenoh entities; keep the returned objects alive."""
        put = self.inbox.put
        ns = self.ns
        return [
            self.session.declare_queryable(keys.tc(ns), lambda q: put("tc", q)),
            self.session.declare_subscriber(
                keys.arm_feedback(ARM, ns), lambda s: put("feedback", s.payload.to_bytes())
            ),
            self.session.liveliness().declare_subscriber(
                keys.all_alive(ns),
                lambda s: put("alive", (str(s.key_expr), s.kind == zenoh.SampleKind.PUT)),
                history=True,
            ),
            self.session.liveliness().declare_token(keys.alive("executive", ns)),
            self.session.declare_queryable(keys.exec_log(ns), lambda q: put("log", q)),
            self.session.declare_queryable(keys.exec_status(ns), lambda q: put("status?", q)),
        ]

    def _overloaded(self, kind: str, query: zenoh.Query) -> None:
        """A telecommand the full inbox cannot take: answered BUSY at once, in the callback."""
        busy = msgs.Ack(id=None, code=msgs.ReplyCode.BUSY, message="executive overloaded; resend")
        with query:
            query.reply(keys.tc(self.ns), msgs.encode(busy))

    def _ask(self, key: str, payload: bytes, kind: str, tag: str | None) -> None:
        """A query to the arm; its answer (or error answer) comes back through the inbox."""

        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                data = reply.ok.payload.to_bytes()
                self.inbox.put(kind, (tag, data) if tag is not None else data)
            elif reply.err is not None:  # an error reply: for a command, an Ack all the same
                data = reply.err.payload.to_bytes()
                self.inbox.put(*(("state_error", data) if kind == "state" else (kind, (tag, data))))

        self.session.get(key, on_reply, payload=payload, timeout=QUERY_TIMEOUT_S)

    # -- the loop ------------------------------------------------------------------------
    def run(self) -> None:
        """Handles inputs until `stopping` is set."""
        self._carry_out(self.decider.start(self.clock()))
        while not self.stopping.is_set():
            wait = min(TICK_S, max(0.0, self.core.wake_at() - self.clock()))
            item = self.inbox.get(wait)
            try:
                if item is not None:
                    self._carry_out(self._handle(*item, self.clock()))
                now = self.clock()
                if now >= self.core.wake_at():
                    self._carry_out(self.decider.handle(Input("tick", now, b"{}"))[0])
            except Exception:  # a bug must not take the node down: log, keep serving
                log.exception("handling %s failed", item[0] if item else "tick")

    def _handle(self, kind: str, value: Any, now: float) -> list[Output]:
        """Turns one inbox item into an `Input`, decides, replies to telecommands."""
        if kind == "alive":
            key, up = value
            node = keys.alive_node(key, self.ns)
            if node is None:
                return []
            if node == GROUND_NODE:
                (self.telemetry.ground_back if up else self.telemetry.ground_lost)()
            if node == ARM_NODE and up:  # before anything is signed for the arm again
                self.arm_link.arm_back()
            return self.decider.handle(alive_input(now, node, up))[0]
        if kind == "log":  # the ground fetches the onboard recording (no decision of the core)
            self._answer_log(value, now)
            return []
        if kind == "status?":  # the ground asks for the current status (no decision of the core)
            self._answer_status(value, now)
            return []
        if kind == "tc":
            query: zenoh.Query = value
            payload = b"" if query.payload is None else query.payload.to_bytes()
            out, ack = self.decider.handle(Input("tc", now, payload))
            reply = ack or msgs.Ack(id=None, code=msgs.ReplyCode.OK)
            with query:
                query.reply(keys.tc(self.ns), msgs.encode(reply))
            return out
        if kind == "ack":
            cid, payload = value
            self.arm_link.on_reply(payload)  # a REPLAYED number: a new block, before a resend
            return self.decider.handle(ack_input(now, cid, payload))[0]
        if kind == "state_error":
            self.arm_link.on_reply(value)
        return self.decider.handle(Input(kind, now, value))[0]

    def _refused(self, query: zenoh.Query, on: str, now: float) -> bool:
        """Checks a query's signature (`Decider.query`); a refusal is answered here (an
        error reply holding the Ack) and True returned."""
        payload = b"" if query.payload is None else query.payload.to_bytes()
        ack = self.decider.query(Input(on, now, payload))
        if ack is not None:
            query.reply_err(msgs.encode(ack))
        return ack is not None

    def _answer_log(self, query: zenoh.Query, now: float) -> None:
        with query:
            if self._refused(query, ON_LOG, now):
                return
            if self.recorder is None:
                refusal = msgs.Ack(
                    id=None,
                    code=msgs.ReplyCode.INFEASIBLE,
                    message="the executive is not recording",
                )
                query.reply_err(msgs.encode(refusal))
            else:
                query.reply(keys.exec_log(self.ns), self.recorder.snapshot())

    def _answer_status(self, query: zenoh.Query, now: float) -> None:
        """Replies with the status last published on `tm/status`, once the query's signature
        is verified.

        Not an input of the core: asking changes nothing in its state (no telemetry sequence
        number is taken), and it needs no ground token. Its verdict is recorded: it used up
        a sequence number of its SA."""
        with query:
            if self._refused(query, ON_STATUS, now):
                return
            if self._last_status is None:
                nothing = msgs.Ack(id=None, code=msgs.ReplyCode.BUSY, message="no status yet")
                query.reply_err(msgs.encode(nothing))
            else:
                query.reply(keys.exec_status(self.ns), self._last_status)

    def _carry_out(self, outputs: list[Output]) -> None:
        """Sends commands, stops and state queries (telemetry is already queued), each
        signed for the arm (`arm_link`) as it leaves; the core and the recording see them
        unsigned."""
        for o in outputs:
            topic, payload = output_record(o, self.ns)
            if isinstance(o, Dispatch | StopArm | QueryArmState):
                try:
                    payload = self.arm_link.payload(o, payload)
                except (ValueError, sqlite3.Error, OSError) as e:
                    self._cannot_sign(f"cannot sign the arm request: {e}")
                    continue
            if isinstance(o, Dispatch):
                self._ask(topic, payload, "ack", o.command.id)
            elif isinstance(o, StopArm):
                self._ask(topic, payload, "ack", o.stop.id)
            elif isinstance(o, QueryArmState):
                self._ask(keys.arm_state(ARM, self.ns), payload, "state", None)
            elif isinstance(o.message, msgs.Status):
                self._last_status = payload

    def _cannot_sign(self, reason: str) -> None:
        """A request that cannot be signed is not sent: the core is told (a `fault` input,
        recorded like any) and holds safe with the reason. What that decides is carried out
        too, except a request that fails to be signed again (the core holds already)."""
        log.error("%s", reason)
        if self._signing_fault:
            return
        self._signing_fault = True
        try:
            self._carry_out(self.decider.handle(fault_input(self.clock(), reason))[0])
        finally:
            self._signing_fault = False


def run_executive(
    conf: zenoh.Config,
    ns: str,
    core: ExecutiveCore,
    state_db: Path | None,
    lease_s: float,
    recorder: Recorder | None = None,
    gate: TcGate | None = None,
    arm_link: ArmLink | None = None,
) -> int:
    """Runs the executive node until SIGINT/SIGTERM."""
    with zenoh.open(conf) as session:
        node = ExecutiveNode(session, ns, core, state_db, lease_s, recorder, gate, arm_link)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.stopping.set())
        entities = node.declare()
        log.info("executive up on %s (arm node %s)", ns, ARM_NODE)
        try:
            node.run()
        finally:
            del entities
            node.telemetry.close()
            node.decider.close()
    return 0
