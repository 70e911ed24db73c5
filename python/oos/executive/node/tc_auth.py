"""Authentication of what the ground sends the executive, before anything acts on it.

Every telecommand on `<ns>/tc` and every query on `<ns>/exec/status` and `<ns>/exec/log`
passes `TcGate.check` first. A signed payload (`oos.tc/2`, `oos.query/1` with `auth`) goes
to `oos.security.SecurityAssociationDB.verify`, which checks, in this order, the SPI, the
MAC, the sequence number against the SA's window (committed to the window database before
it returns) and the role. An unsigned one (`oos.tc/1`, no `auth`, an empty query) is
refused UNAUTHENTICATED, unless the executive runs `--insecure` (lab only), which takes it
unchecked. An authentic payload on the wrong key (a signed `abort` sent to `exec/status`)
is refused FORMAT_ERROR: its signature grants what it says, not what it was sent to.

The gate knows nothing of the core, and the core nothing of keys: the decider asks the
gate and hands the core only what it let through (`decider.Decider`). The gate's decision
time is the executive's clock at the input, so `oos replay --verify` re-derives every
verdict from the recording (`recording.auth_replay`): `judge` is the one function both use.
"""

from __future__ import annotations

import json
import logging
import os
import sqlite3
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any, Protocol

from oos import msgs
from oos.msgs.tc import QUERY_SCHEMA, TC_SCHEMA, TC_SCHEMA_UNSIGNED
from oos.msgs.validate import MAX_ID_LENGTH
from oos.security import SecurityAssociationDB, Verdict
from oos.security.keys import format_time
from oos.security.verdict import MAX_PAYLOAD

__all__ = [
    "ON_LOG",
    "ON_STATUS",
    "ON_TC",
    "QUERY_KINDS",
    "VERDICT_TOPIC",
    "TcGate",
    "Verifier",
    "default_windows_path",
    "judge",
    "refusal",
    "verdict_record",
]

log = logging.getLogger("oos.exec")

ON_TC = "tc"
ON_STATUS = "status"
ON_LOG = "fetch-log"
QUERY_KINDS = (ON_STATUS, ON_LOG)
"""The input kinds of the two queries in a recording (`exec/in/status`,
`exec/in/fetch-log`): recorded for their verdicts, never fed to the core."""
VERDICT_TOPIC = "exec/auth"
"""Recordings only: the verdict on each telecommand and query, right after its input."""

_TC_ACTIONS = frozenset({"goal", "pause", "resume", "abort"})
_KEY_OF = {ON_TC: "tc", ON_STATUS: "exec/status", ON_LOG: "exec/log"}

UNSIGNED = (
    f"unsigned telecommand or query ({TC_SCHEMA_UNSIGNED}, or no auth): this executive "
    f"accepts only {TC_SCHEMA} telecommands and {QUERY_SCHEMA} queries "
    "signed with a key it knows (auth {spi, seq, mac}; oos ground --key FILE signs; "
    "docs/security.md)"
)
INSECURE = "accepted unsigned: the executive runs --insecure (lab only)"
UNCHECKED = "accepted without checking its signature: the executive runs --insecure, no --keys"


class Verifier(Protocol):
    """What checks a signed payload: `SecurityAssociationDB`, or a replay's stand-in."""

    def verify(self, payload: bytes, ns: str) -> Verdict: ...


def judge(on: str, payload: bytes, ns: str, verifier: Verifier | None, insecure: bool) -> Verdict:
    """The verdict on one payload that arrived on `on` (ON_TC, ON_STATUS, ON_LOG)."""
    if _unsigned(payload):
        if insecure:
            return Verdict(msgs.ReplyCode.OK, INSECURE, action=on if on != ON_TC else None)
        return Verdict(msgs.ReplyCode.UNAUTHENTICATED, UNSIGNED)
    if verifier is None:
        if insecure:
            return Verdict(msgs.ReplyCode.OK, UNCHECKED)
        raise ValueError("no verifier and not insecure: nothing can be accepted")
    verdict = verifier.verify(payload, ns)
    if verdict.ok and not _fits(on, verdict.action):
        return replace(
            verdict,
            code=msgs.ReplyCode.FORMAT_ERROR,
            message=f"a signed {verdict.action or 'command'} sent to {_KEY_OF[on]}, "
            f"which takes {'a telecommand' if on == ON_TC else 'a ' + on + ' query'}",
        )
    return verdict


def _unsigned(payload: bytes) -> bool:
    """An empty payload, or a JSON object that is `oos.tc/1` or has no `auth`."""
    if not payload.strip():
        return True
    if len(payload) > MAX_PAYLOAD:
        return False  # the verifier refuses it by size
    try:
        obj = json.loads(payload)
    except (ValueError, RecursionError):
        return False  # the verifier answers FORMAT_ERROR
    return isinstance(obj, dict) and (
        obj.get("schema") == TC_SCHEMA_UNSIGNED or obj.get("auth") is None
    )


def _fits(on: str, action: str | None) -> bool:
    return action in _TC_ACTIONS if on == ON_TC else action == on


def verdict_record(on: str, verdict: Verdict) -> bytes:
    """The recorded form of a verdict (topic VERDICT_TOPIC; docs/recording.md)."""
    return json.dumps(
        {"on": on, "code": str(verdict.code), "message": verdict.message, "spi": verdict.spi,
         "seq": verdict.seq, "role": None if verdict.role is None else str(verdict.role),
         "action": verdict.action},
        sort_keys=True,
    ).encode()  # fmt: skip


def refusal(verdict: Verdict, payload: bytes) -> msgs.Ack:
    """The reply to a refused telecommand or query: its code and why, with its id if any."""
    cid: Any = None
    if verdict.command is not None:
        cid = verdict.command.get("id")
    else:
        try:
            obj = json.loads(payload) if len(payload) <= MAX_PAYLOAD else None
            cid = obj.get("id") if isinstance(obj, dict) else None
        except (ValueError, RecursionError):
            cid = None
    ok_id = isinstance(cid, str) and cid and cid == cid.strip() and len(cid) <= MAX_ID_LENGTH
    return msgs.Ack(id=cid if ok_id else None, code=verdict.code, message=verdict.message)


class _Now:
    """The decision time handed to the SA database (its validity checks read it)."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class TcGate:
    """The executive's authentication: its SA database (None: `--insecure` without keys)."""

    def __init__(
        self, ns: str, sadb: SecurityAssociationDB | None, insecure: bool, now: _Now | None = None
    ) -> None:
        if sadb is None and not insecure:
            raise ValueError("an executive without keys must run --insecure")
        self.ns = ns
        self.sadb = sadb
        self.insecure = insecure
        self._now = now or _Now()

    @classmethod
    def from_keys(
        cls, key_sources: Iterable[Path], windows: Path, ns: str, insecure: bool = False
    ) -> TcGate:
        """A gate accepting the SAs of `key_sources`, its windows kept in `windows`."""
        sources = list(key_sources)
        now = _Now()
        sadb = SecurityAssociationDB.from_files(sources, windows, clock=now)
        if not sadb.associations:
            sadb.close()
            names = ", ".join(str(s) for s in sources)
            raise ValueError(f"--keys {names}: no key files (*.key.json) there")
        return cls(ns, sadb, insecure, now)

    def check(self, on: str, payload: bytes, now: float) -> Verdict:
        """The verdict on `payload` arrived on `on` at `now` (the window is committed).

        A window that cannot be written refuses the command EXECUTION_ERROR (it did not
        act, and may be resent): nothing is accepted that a restart could accept again."""
        self._now.t = now
        try:
            return judge(on, payload, self.ns, self.sadb, self.insecure)
        except (sqlite3.Error, OSError) as e:
            log.error("cannot write the telecommand windows: %s", e)
            return Verdict(
                msgs.ReplyCode.EXECUTION_ERROR,
                f"not accepted: the executive cannot write its telecommand windows ({e}); resend",
            )

    def snapshot(self) -> dict[str, Any]:
        """What a replay needs to decide as this gate did: the mode, the SAs (no keys) and
        their windows now. Recorded in the start input."""
        out: dict[str, Any] = {"insecure": self.insecure, "verified": self.sadb is not None}
        if self.sadb is None:
            return out
        sas, windows = [], {}
        for spi, sa in sorted(self.sadb.associations.items()):
            sas.append({
                "spi": spi, "role": str(sa.role), "label": sa.label, "check": sa.check_value,
                "valid_from": sa.valid_from, "retire_at": sa.retire_at,
            })  # fmt: skip
            windows[str(spi)] = self.sadb.window(spi).to_record()
        return out | {"sas": sas, "windows": windows}

    def describe(self) -> str:
        """One line for the log at start."""
        if self.sadb is None:
            return "INSECURE: no --keys, every telecommand is accepted unchecked (lab only)"
        sas = ", ".join(
            f"SPI {sa.spi} {sa.role}"
            + (f" until {format_time(sa.retire_at)}" if sa.retire_at is not None else "")
            for sa in self.sadb.associations.values()
        )
        where = f"windows in {self.sadb.state_path}"
        if self.insecure:
            return f"INSECURE: unsigned telecommands accepted (lab only); signed: {sas}; {where}"
        return f"telecommands must be signed: {sas}; {where}"

    def close(self) -> None:
        if self.sadb is not None:
            self.sadb.close()


def default_windows_path(state_db: Path | None, servicer: str) -> Path:
    """Where the telecommand windows are kept when `--windows` is not given: next to the
    state file (`exec.sqlite` -> `exec.tc-windows.sqlite`); without one, in the user's
    state directory (`$XDG_STATE_HOME`, else `~/.local/state`), `oos/<servicer>/`."""
    if state_db is not None:
        return state_db.with_name(f"{state_db.stem}.tc-windows.sqlite")
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "oos" / servicer / "tc-windows.sqlite"
