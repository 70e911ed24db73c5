"""One decision of the executive, without Zenoh: record the input, feed it to the core,
persist what changed, queue the telemetry, and only then hand back the outputs to carry out.

`Decider.handle` is the step the node runs for every input. The order is what makes a crash
at any point safe (docs/executive.md#persistence): the state file holds the new state (the
arm-id counter, the telemetry seq, the answered telecommand ids, the telemetry rows) before
a command, a stop, a reply or a telemetry message leaves. If the state file cannot be
written the executive holds safe: a `fault` input says why (recorded like any input, so a
replay decides the same), the commands of that decision are not sent, and an accepted
telecommand is answered EXECUTION_ERROR instead of OK.

A telecommand reaches the core only if the gate (`tc_auth.TcGate`) lets it through; a
refused one is answered with the gate's code and never decoded. The gate's verdict on every
telecommand and query is recorded right after its input (`tc_auth.VERDICT_TOPIC`), so a
replay checks the verdicts like any other decision. Without a gate (in-process tests, the
benches' cores) every telecommand goes to the core.
"""

from __future__ import annotations

import hashlib
import logging
import sqlite3
from pathlib import Path
from typing import Protocol

import msgspec

from oos import msgs
from oos.executive.node.core import Dispatch, ExecutiveCore, Output, QueryArmState, StopArm
from oos.executive.node.core_state import ARM
from oos.executive.node.inputs import Input, fault_input, feed, start_input
from oos.executive.node.store import ExecutiveStore
from oos.executive.node.tc_auth import ON_TC, VERDICT_TOPIC, TcGate, refusal, verdict_record
from oos.executive.node.telemetry import Row, TelemetryBuffer
from oos.executive.world.snapshot import world_snapshot
from oos.msgs import keys

__all__ = ["STATE_QUERY_TOPIC", "Decider", "Recorder", "output_record", "store_identity"]

log = logging.getLogger("oos.exec")
STATE_QUERY_TOPIC = "exec/out/state_query"
"""Recordings only: where a state query is recorded (it goes to the arm as a query)."""


class Recorder(Protocol):
    """Where the node writes every input and output (executive.recording.OnboardLog)."""

    def input(self, item: Input) -> None: ...

    def output(self, topic: str, payload: bytes, now: float) -> None: ...

    def snapshot(self) -> bytes: ...


def output_record(o: Output, ns: str) -> tuple[str, bytes]:
    """Where an output goes and what it carries: the one encoding shared by sending,
    recording (`oos exec --record`) and comparing (`oos replay --verify`)."""
    if isinstance(o, Dispatch):
        return keys.arm_cmd(ARM, ns), msgs.encode(o.command)
    if isinstance(o, QueryArmState):
        return STATE_QUERY_TOPIC, msgs.encode(o.request)
    if isinstance(o, StopArm):
        return keys.arm_stop(ARM, ns), msgs.encode(o.stop)
    m = o.message
    if isinstance(m, msgs.Status):
        return keys.tm_status(ns), msgs.encode(m)
    if isinstance(m, msgs.Plan):
        return keys.tm_plan(ns), msgs.encode(m)
    if isinstance(m, msgs.Event):
        return keys.tm_event(ns), msgs.encode(m)
    return keys.tm_world(ns), msgs.encode(m)


def store_identity(core: ExecutiveCore) -> str:
    """What a state file must belong to: the scenario's name and its start state."""
    start = msgspec.json.encode(world_snapshot(core.model))
    return f"{core.scenario}#{hashlib.sha256(start).hexdigest()[:16]}"


class Decider:
    """The core, its state file and its telemetry buffer, one input at a time."""

    def __init__(
        self,
        core: ExecutiveCore,
        state_db: Path | None = None,
        telemetry: TelemetryBuffer | None = None,
        recorder: Recorder | None = None,
        ns: str = keys.DEFAULT_NS,
        gate: TcGate | None = None,
    ) -> None:
        self.core = core
        self.ns = ns
        self.recorder = recorder
        self.gate = gate
        self.store = ExecutiveStore(state_db, store_identity(core)) if state_db else None
        self.restored = self.store.load(core) if self.store is not None else False
        self.downlink = telemetry or TelemetryBuffer(None, 1.0, threaded=False)
        if self.store is not None:
            self.downlink.restore(self.store.outbox())

    def close(self) -> None:
        if self.store is not None:
            self.store.close()

    def start(self, now: float) -> list[Output]:
        """The start input: what was restored, what was set aside."""
        notes = tuple(self.store.notes) if self.store is not None else ()
        auth = self.gate.snapshot() if self.gate is not None else None
        return self.handle(start_input(now, self.restored, notes, auth))[0]

    def query(self, item: Input) -> msgs.Ack | None:
        """Checks a query (`item.kind` ON_STATUS or ON_LOG): None when it may be answered,
        else the refusal. Recorded (input and verdict) when there is a gate: a query uses
        up a sequence number, which a replay must know of. Not an input of the core."""
        if self.gate is None:
            return None
        if self.recorder is not None:
            self.recorder.input(item)
        verdict = self.gate.check(item.kind, item.payload, item.time)
        if self.recorder is not None:
            self.recorder.output(VERDICT_TOPIC, verdict_record(item.kind, verdict), item.time)
        return None if verdict.ok else refusal(verdict, item.payload)

    def handle(self, item: Input) -> tuple[list[Output], msgs.Ack | None]:
        """Decides on one input; returns the outputs to carry out and, for a telecommand, the
        reply. Telemetry among the outputs is already queued for the ground."""
        out, ack = self._decide(item)
        if not out and ack is None:  # nothing to carry out: nothing that must be saved first
            return out, ack
        try:
            self._persist(out)
        except (sqlite3.Error, OSError) as e:
            reason = f"cannot write the state file: {e}"
            log.error("%s", reason)
            more, _ = self._decide(fault_input(item.time, reason))
            kept: list[Output] = [o for o in out if not isinstance(o, Dispatch)]
            out = kept + more
            if ack is not None and ack.ok:
                ack = msgs.Ack(
                    id=ack.id, code=msgs.ReplyCode.EXECUTION_ERROR,
                    message=f"accepted, but {reason}: holding safe",
                )  # fmt: skip
            self.downlink.put(self._rows(out))
        return out, ack

    def _decide(self, item: Input) -> tuple[list[Output], msgs.Ack | None]:
        if self.recorder is not None:
            self.recorder.input(item)
        if item.kind == "tc" and self.gate is not None:
            verdict = self.gate.check(ON_TC, item.payload, item.time)
            if self.recorder is not None:
                self.recorder.output(VERDICT_TOPIC, verdict_record(ON_TC, verdict), item.time)
            if not verdict.ok:
                return [], refusal(verdict, item.payload)
        out, ack = feed(self.core, item)
        if self.recorder is not None:
            for o in out:
                self.recorder.output(*output_record(o, self.ns), item.time)
        return out, ack

    def _rows(self, out: list[Output]) -> list[Row]:
        return [
            (o.message.seq or 0, *output_record(o, self.ns))
            for o in out
            if not isinstance(o, Dispatch | QueryArmState | StopArm)
        ]

    def _persist(self, out: list[Output]) -> None:
        rows = self._rows(out)
        if self.store is not None:
            self.store.commit(self.core, rows, self.downlink.take_settled())
        self.downlink.put(rows)
