"""The campaign's ground station: telecommands resent until answered, and telemetry kept in
arrival order with its own `seq` bookkeeping (a `seq` used for two different messages is
seen here, where `GroundWatcher` would drop the second as a repeat).

Every telecommand that is a JSON object is signed with the operator key as it is sent
(`Ground.sign`), each send with a fresh sequence number: a resend is the same command (same
id), which the executive answers REPLAYED from its memory of ids. Payloads that are not a
JSON object (the malformed ones) go as they are."""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from oos import msgs
from oos.deploy.processes import endpoint
from oos.ground.watcher import GroundWatcher, missing_seqs
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.msgs.tc import TC_SCHEMA, TC_SCHEMA_UNSIGNED
from oos.security import Signer

NS = keys.DEFAULT_NS
FINAL = {msgs.ExecState.DONE, msgs.ExecState.HOLDING_SAFE, msgs.ExecState.ABORTED}


class Tc:
    """One telecommand, resent (same bytes, same id) until the executive answers it."""

    def __init__(self, label: str, payload: bytes, tc_id: str | None, reply_timeout: float = 3.0):
        self.label = label
        self.payload = payload
        self.tc_id = tc_id
        self.reply_timeout = reply_timeout
        self.sends = 0
        self.answers: list[tuple[float, str, str]] = []  # (time, code, message)
        self.done = threading.Event()

    def run(
        self,
        session: zenoh.Session,
        until: float,
        stop: threading.Event,
        sign: Callable[[bytes], bytes] | None = None,
    ) -> None:
        try:
            while not stop.is_set() and time.monotonic() < until:
                self.sends += 1
                payload = self.payload if sign is None else sign(self.payload)
                for reply in session.get(keys.tc(NS), payload=payload, timeout=self.reply_timeout):
                    sample = reply.ok if reply.ok is not None else reply.err
                    if sample is not None:
                        self.answers.append((time.monotonic(), *_ack_text(sample)))
                        return
                stop.wait(0.1)
        finally:
            self.done.set()

    @property
    def code(self) -> str | None:
        return self.answers[0][1] if self.answers else None


def _ack_text(sample: zenoh.Sample) -> tuple[str, str]:
    try:
        ack = msgs.decode(sample.payload.to_bytes(), msgs.Ack)
    except msgs.DecodeError as e:
        return "UNREADABLE_REPLY", str(e)
    return str(ack.code), ack.message


class Ground:
    """The ground station: telemetry in arrival order, with its own seq bookkeeping."""

    def __init__(self, port: int, lease_ms: int, key: Path | None = None) -> None:
        self.signer = Signer.from_key_file(key) if key is not None else None
        self.session = zenoh.open(session_config(connect=[endpoint(port)], lease_ms=lease_ms))
        self.sub = self.session.declare_subscriber(keys.all_tm(NS))  # before the token
        self.token = self.session.liveliness().declare_token(keys.alive("ground", NS))
        self.watcher = GroundWatcher()
        self.by_seq: dict[int, bytes] = {}
        self.reused: set[int] = set()
        self.status: msgs.Status | None = None  # the latest to arrive
        self.final_at: float | None = None
        self.not_before = 0.0
        """Wall time before which a status cannot end the run (an executive restarted then:
        only its new instance's word counts)."""
        self.bad: list[str] = []

    def drain(self, goal_id: str | None) -> None:
        while (s := self.sub.try_recv()) is not None:
            key, data = str(s.key_expr), s.payload.to_bytes()
            try:
                msg = msgs.decode(data, _tm_type(key))
            except (msgs.DecodeError, KeyError) as e:
                self.bad.append(f"{key}: {e}")
                continue
            seq = msg.seq
            if seq is not None:
                if seq in self.by_seq and self.by_seq[seq] != data:
                    self.reused.add(seq)
                self.by_seq.setdefault(seq, data)
            self.watcher.take(key, data)
            if isinstance(msg, msgs.Status) and msg.time >= self.not_before:
                self.status = msg
                if msg.goal_id == goal_id and msg.state in FINAL:
                    self.final_at = self.final_at or time.monotonic()
                elif msg.state not in FINAL:
                    self.final_at = None

    def sign(self, payload: bytes) -> bytes:
        """`payload` signed for NS (an `oos.tc/1` one as `oos.tc/2`), if it is a JSON object
        and there is a key; else as it is."""
        if self.signer is None:
            return payload
        try:
            obj = json.loads(payload)
        except (ValueError, RecursionError):
            return payload
        if not isinstance(obj, dict):
            return payload
        if obj.get("schema") == TC_SCHEMA_UNSIGNED:
            obj["schema"] = TC_SCHEMA
        return self.signer.sign_bytes(obj, NS)

    def restarted(self) -> None:
        """The executive was just restarted: wait for a status of its new instance."""
        self.not_before = time.time()
        self.final_at = None

    def gaps(self) -> list[int]:
        return missing_seqs(self.by_seq.keys())

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.token.undeclare()  # type: ignore[no-untyped-call]
        with contextlib.suppress(Exception):
            self.session.close()
        if self.signer is not None:
            self.signer.close()


def _tm_type(key: str) -> type[Any]:
    return {
        "status": msgs.Status,
        "plan": msgs.Plan,
        "event": msgs.Event,
        "world": msgs.WorldTelemetry,
    }[key.rsplit("/", 1)[-1]]
