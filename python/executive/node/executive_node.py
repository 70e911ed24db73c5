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
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

import msgs
from executive.node.core import Dispatch, ExecutiveCore, Output, Publish, QueryArmState
from executive.node.store import ExecutiveStore
from executive.node.telemetry import TelemetryBuffer
from msgs import keys

log = logging.getLogger("oos.exec")
TICK_S = 0.25
STATUS_EVERY_S = 1.0
COMMAND_REPLY_TIMEOUT_S = 3.0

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
        record: Callable[[str, float, bytes], None] | None = None,
    ) -> None:
        self.session = session
        self.ns = ns
        self.core = core
        self.store = store
        self.record = record  # (input kind, time, payload) of every input, for replay
        self.inbox: queue.Queue[Item] = queue.Queue()
        self.stopping = threading.Event()
        self._publishers = {
            k: session.declare_publisher(k, congestion_control=zenoh.CongestionControl.BLOCK)
            for k in (keys.tm_status(ns), keys.tm_plan(ns), keys.tm_event(ns), keys.tm_world(ns))
        }
        self.telemetry = TelemetryBuffer(lambda k, p: self._publishers[k].put(p), lease_s)
        self._last_status = 0.0
        self._last_state_query = 0.0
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
        ]

    def _dispatch(self, cmd: msgs.ArmCommand) -> None:
        cid = cmd.id

        def on_reply(reply: zenoh.Reply) -> None:
            if reply.ok is not None:
                self.inbox.put(("ack", (cid, reply.ok.payload.to_bytes())))

        self.session.get(
            keys.arm_cmd("worker", self.ns),
            on_reply,
            payload=msgs.encode(cmd),
            timeout=COMMAND_REPLY_TIMEOUT_S,
            congestion_control=zenoh.CongestionControl.BLOCK,
        )

    def _query_state(self) -> None:
        self._last_state_query = time.time()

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
                kind, value = self.inbox.get(timeout=TICK_S)
            except queue.Empty:
                kind, value = "tick", None
            now = time.time()
            try:
                self._carry_out(self._handle(kind, value, now))
            except Exception:  # a bug must not take the node down: log, keep serving
                log.exception("handling %s failed", kind)

    def _handle(self, kind: str, value: Any, now: float) -> list[Output]:
        core = self.core
        if kind == "tc":
            return self._telecommand(value, now)
        if kind == "tick":
            return self._tick(now)
        if kind == "alive":
            key, up = value
            node = keys.alive_node(key, self.ns)
            if node == "ground":
                if up:
                    self.telemetry.ground_back()
                else:
                    self.telemetry.ground_lost()
            if node is None:
                return []
            self._record("alive", now, f"{node}={'up' if up else 'down'}".encode())
            out = core.on_link(node, up, now)
            if node == "arm-worker" and up and self._restarted:
                self._restarted = False
                out += core.on_start(now)
            return out
        self._record(kind, now, value if kind != "ack" else value[1])
        try:
            if kind == "feedback":
                return core.on_feedback(msgs.decode(value, msgs.ArmFeedback), now)
            if kind == "ack":
                cid, payload = value
                return core.on_ack(cid, msgs.decode(payload, msgs.Ack), now)
            if kind == "state":
                return core.on_arm_state(msgs.decode(value, msgs.StateReply), now)
        except msgs.DecodeError as e:
            log.warning("dropped a malformed %s message: %s", kind, e)
        return []

    def _tick(self, now: float) -> list[Output]:
        core = self.core
        out: list[Output] = []
        if core.reconcile_pending and core.arm_up and now - self._last_state_query > 1.0:
            out.append(QueryArmState())
        pending = core.progress.pending
        overdue = pending is not None and now > pending["deadline"]
        if overdue or now - self._last_status >= STATUS_EVERY_S:
            self._last_status = now
            self._record("tick", now, b"")
            out += core.on_tick(now)
        return out

    def _telecommand(self, query: zenoh.Query, now: float) -> list[Output]:
        payload = b"" if query.payload is None else query.payload.to_bytes()
        self._record("tc", now, payload)
        out: list[Output] = []
        try:
            tc = msgs.decode_tc(payload)
        except msgs.DecodeError as e:
            ack = msgs.Ack(id=e.id, code=e.code, message=str(e))
        else:
            ack, out = self.core.on_telecommand(tc, now)
        with query:
            query.reply(keys.tc(self.ns), msgs.encode(ack))
        return out

    def _carry_out(self, outputs: list[Output]) -> None:
        for o in outputs:
            if isinstance(o, Dispatch):
                self._dispatch(o.command)
            elif isinstance(o, QueryArmState):
                self._query_state()
            elif isinstance(o, Publish):
                self.telemetry.publish(_key(o.message, self.ns), msgs.encode(o.message))

    def _record(self, kind: str, now: float, payload: bytes) -> None:
        if self.record is not None:
            self.record(kind, now, payload)


def _key(message: Any, ns: str) -> str:
    if isinstance(message, msgs.Status):
        return keys.tm_status(ns)
    if isinstance(message, msgs.Plan):
        return keys.tm_plan(ns)
    if isinstance(message, msgs.Event):
        return keys.tm_event(ns)
    return keys.tm_world(ns)


def run_executive(
    conf: zenoh.Config, ns: str, core: ExecutiveCore, state_db: Path | None, lease_s: float
) -> int:
    """Runs the executive node until SIGINT/SIGTERM."""
    store = ExecutiveStore(state_db) if state_db is not None else None
    with zenoh.open(conf) as session:
        node = ExecutiveNode(session, ns, core, store, lease_s)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.stopping.set())
        entities = node.declare()
        log.info("executive up on %s", ns)
        node.run()
        del entities
    if store is not None:
        store.close()
    return 0
