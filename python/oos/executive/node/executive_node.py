"""The executive as a Zenoh node: moves bytes between Zenoh and `ExecutiveCore`.

One thread makes every decision: Zenoh callbacks only put what arrived on a queue (they never
block or call Zenoh), and the loop takes items in order, hands them to the core with the
time they are handled, and carries out the core's outputs (dispatch a command, query the arm's
state, publish telemetry through the ground buffer). Session settings come from
`msgs.session` like every other node.
"""

from __future__ import annotations

import logging
import queue
import signal
import threading
import time
from pathlib import Path
from typing import Any, Protocol

import zenoh

from oos import msgs
from oos.executive.node.core import Dispatch, ExecutiveCore, Output, QueryArmState
from oos.executive.node.inputs import Input, ack_input, alive_input, feed
from oos.executive.node.store import ExecutiveStore
from oos.executive.node.telemetry import TelemetryBuffer
from oos.msgs import keys

log = logging.getLogger("oos.exec")
TICK_S = 0.25
STATUS_EVERY_S = 1.0
COMMAND_REPLY_TIMEOUT_S = 3.0
STATE_QUERY_TOPIC = "exec/out/state_query"  # recordings only: a state query is not a message

Item = tuple[str, Any]


class ExecutiveNode:
    """The executive's I/O around one `ExecutiveCore`."""

    def __init__(
        self,
        session: zenoh.Session,
        ns: str,
        core: ExecutiveCore,
        store: ExecutiveStore | None,
        lease_s: float,
        recorder: Recorder | None = None,
    ) -> None:
        self.session = session
        self.ns = ns
        self.core = core
        self.store = store
        self.recorder = recorder  # every input and output, for `oos replay --verify`
        self.inbox: queue.Queue[Item] = queue.Queue()
        self.stopping = threading.Event()
        self._publishers = {
            k: session.declare_publisher(k, congestion_control=zenoh.CongestionControl.BLOCK)
            for k in (keys.tm_status(ns), keys.tm_plan(ns), keys.tm_event(ns), keys.tm_world(ns))
        }
        self.telemetry = TelemetryBuffer(lambda k, p: self._publishers[k].put(p), lease_s)
        self._last_tick = 0.0
        self._last_status: bytes | None = None  # the answer to a status query
        self._restarted = False
        if store is not None:
            self._restarted = store.load(core)
            core.on_change = lambda: store.save(core)

    # -- Zenoh side: callbacks only enqueue ----------------------------------------------
    def declare(self) -> list[Any]:
        """Declares the node's Zenoh entities; keep the returned objects alive."""
        put = self.inbox.put
        ns = self.ns
        return [
            self.session.declare_queryable(keys.tc(ns), lambda q: put(("tc", q))),
            self.session.declare_subscriber(
                keys.arm_feedback("worker", ns), lambda s: put(("feedback", s.payload.to_bytes()))
            ),
            self.session.liveliness().declare_subscriber(
                keys.all_alive(ns),
                lambda s: put(("alive", (str(s.key_expr), s.kind == zenoh.SampleKind.PUT))),
                history=True,
            ),
            self.session.liveliness().declare_token(keys.alive("executive", ns)),
            self.session.declare_queryable(keys.exec_log(ns), lambda q: put(("log", q))),
            self.session.declare_queryable(keys.exec_status(ns), lambda q: put(("status?", q))),
        ]

    def _dispatch(self, cid: str, payload: bytes) -> None:
        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                self.inbox.put(("ack", (cid, reply.ok.payload.to_bytes())))

        self.session.get(
            keys.arm_cmd("worker", self.ns),
            on_reply,
            payload=payload,
            timeout=COMMAND_REPLY_TIMEOUT_S,
            congestion_control=zenoh.CongestionControl.BLOCK,
        )

    def _query_state(self) -> None:
        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                self.inbox.put(("state", reply.ok.payload.to_bytes()))

        self.session.get(
            keys.arm_state("worker", self.ns),
            on_reply,
            payload=msgs.encode(msgs.StateRequest()),
            timeout=COMMAND_REPLY_TIMEOUT_S,
        )

    # -- the loop ------------------------------------------------------------------------
    def run(self) -> None:
        """Handles inputs until `stopping` is set."""
        while not self.stopping.is_set():
            try:
                item: Item | None = self.inbox.get(timeout=TICK_S)
            except queue.Empty:
                item = None
            now = time.time()
            try:
                if item is not None:
                    self._carry_out(self._handle(*item, now))
                self._carry_out(self._tick(now))  # also under steady traffic: deadlines
            except Exception:  # a bug must not take the node down: log, keep serving
                log.exception("handling %s failed", item[0] if item else "tick")

    def _handle(self, kind: str, value: Any, now: float) -> list[Output]:
        """Turns one inbox item into `Input`s (recorded), feeds them, replies to telecommands."""
        if kind == "alive":
            key, up = value
            node = keys.alive_node(key, self.ns)
            if node is None:
                return []
            if node == "ground":
                if up:
                    self.telemetry.ground_back()
                else:
                    self.telemetry.ground_lost()
            out = self._feed(alive_input(now, node, up))
            if node == "arm-worker" and up and self._restarted:
                self._restarted = False
                out += self._feed(Input("start", now, b"{}"))
            return out
        if kind == "log":  # the ground fetches the onboard recording (no decision involved)
            with value:
                if self.recorder is None:
                    value.reply_err(
                        msgs.encode(
                            msgs.Ack(
                                id=None,
                                code=msgs.ReplyCode.INFEASIBLE,
                                message="the executive is not recording",
                            )
                        )
                    )
                else:
                    value.reply(keys.exec_log(self.ns), self.recorder.snapshot())
            return []
        if kind == "status?":  # the ground asks for the current status (no decision involved)
            self._answer_status(value)
            return []
        if kind == "tc":
            query: zenoh.Query = value
            payload = b"" if query.payload is None else query.payload.to_bytes()
            item = Input("tc", now, payload)
            self._record(item)
            out, ack = feed(self.core, item)
            with query:
                query.reply(
                    keys.tc(self.ns), msgs.encode(ack or msgs.Ack(id=None, code=msgs.ReplyCode.OK))
                )
            return out
        if kind == "ack":
            cid, payload = value
            return self._feed(ack_input(now, cid, payload))
        return self._feed(Input(kind, now, value))

    def _answer_status(self, query: zenoh.Query) -> None:
        """Replies with the status last published on `tm/status` (at most a heartbeat old).

        Not an input of the core: asking changes nothing (no sequence number is taken), so
        recordings and `oos replay --verify` do not see it, and it needs no ground token."""
        with query:
            if self._last_status is None:
                nothing = msgs.Ack(id=None, code=msgs.ReplyCode.BUSY, message="no status yet")
                query.reply_err(msgs.encode(nothing))
            else:
                query.reply(keys.exec_status(self.ns), self._last_status)

    def _feed(self, item: Input) -> list[Output]:
        self._record(item)
        return feed(self.core, item)[0]

    def _tick(self, now: float) -> list[Output]:
        """A tick input once a second, and as soon as the command in flight is overdue."""
        if not self.core.overdue(now) and now - self._last_tick < STATUS_EVERY_S:
            return []
        self._last_tick = now
        return self._feed(Input("tick", now, b"{}"))

    def _carry_out(self, outputs: list[Output]) -> None:
        for o in outputs:
            topic, payload = output_record(o, self.ns)
            if self.recorder is not None:
                self.recorder.output(topic, payload, time.time())
            if isinstance(o, Dispatch):
                self._dispatch(o.command.id, payload)
            elif isinstance(o, QueryArmState):
                self._query_state()
            else:
                if isinstance(o.message, msgs.Status):
                    self._last_status = payload
                self.telemetry.publish(topic, payload)

    def _record(self, item: Input) -> None:
        if self.recorder is not None:
            self.recorder.input(item)


class Recorder(Protocol):
    """Where the node writes every input and output (executive.recording.OnboardLog)."""

    def input(self, item: Input) -> None: ...

    def output(self, topic: str, payload: bytes, now: float) -> None: ...

    def snapshot(self) -> bytes: ...


def output_record(o: Output, ns: str) -> tuple[str, bytes]:
    """Where an output goes and what it carries: the one encoding shared by sending,
    recording (`oos exec --record`) and comparing (`oos replay --verify`)."""
    if isinstance(o, Dispatch):
        return keys.arm_cmd("worker", ns), msgs.encode(o.command)
    if isinstance(o, QueryArmState):
        return STATE_QUERY_TOPIC, b"{}"
    m = o.message
    if isinstance(m, msgs.Status):
        return keys.tm_status(ns), msgs.encode(m)
    if isinstance(m, msgs.Plan):
        return keys.tm_plan(ns), msgs.encode(m)
    if isinstance(m, msgs.Event):
        return keys.tm_event(ns), msgs.encode(m)
    return keys.tm_world(ns), msgs.encode(m)


def run_executive(
    conf: zenoh.Config,
    ns: str,
    core: ExecutiveCore,
    state_db: Path | None,
    lease_s: float,
    recorder: Recorder | None = None,
) -> int:
    """Runs the executive node until SIGINT/SIGTERM."""
    store = ExecutiveStore(state_db) if state_db is not None else None
    with zenoh.open(conf) as session:
        node = ExecutiveNode(session, ns, core, store, lease_s, recorder)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.stopping.set())
        entities = node.declare()
        log.info("executive up on %s", ns)
        node.run()
        del entities
    if store is not None:
        store.close()
    return 0
