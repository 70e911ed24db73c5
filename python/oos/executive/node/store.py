"""Persistence of the executive (SQLite): goal, plan, progress, its side of the arm link,
world model, counters, the answered telecommands and the telemetry not yet delivered, so
that a killed and restarted executive resumes without repeating or skipping an operator.

Everything one input changed is written in one transaction (`commit`) before any of its
outputs is carried out (`decider`). Durability: WAL journal with `synchronous=FULL`, so a
commit that returned survives a power loss, and an arm id or sequence number handed out is
never handed out again.

The file is versioned (`PRAGMA user_version`, `VERSION`). On opening, a file that cannot be
used is never used: a damaged one, one of another scenario (`identity`), or one without a
version (written before versioning) is renamed `<file>.<why>-<n>` and a fresh file started;
`notes` say so (the executive reports them as events). A file of a newer version is refused
with an error: it is not ours to rename. Counters of a set-aside file are carried over when
they can be read, so telemetry `seq` still increases.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import msgspec

from oos import msgs
from oos.executive.node.core import ExecutiveCore
from oos.executive.node.progress import Saved
from oos.executive.world.snapshot import state_from_snapshot, world_snapshot

__all__ = ["VERSION", "ExecutiveStore", "StoreError"]

VERSION = 2
UNVERSIONED_SEQ_MARGIN = 100_000
"""Added to the seq of a pre-versioning file, which did not save every seq it used."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS executive (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    saved BLOB NOT NULL, world BLOB NOT NULL, faults BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS telecommands (
    id TEXT PRIMARY KEY, n INTEGER NOT NULL, digest TEXT NOT NULL, code TEXT NOT NULL,
    message TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS outbox (seq INTEGER PRIMARY KEY, key TEXT NOT NULL, payload BLOB);
"""
Row = tuple[int, str, bytes]


class StoreError(ValueError):
    """The state file cannot be used and must not be touched (a newer version)."""


class _Unusable(Exception):
    def __init__(self, why: str, detail: str, counters: tuple[int, int] | None = None) -> None:
        super().__init__(detail)
        self.why, self.counters = why, counters


class ExecutiveStore:
    """The executive's persistent state in one SQLite file."""

    def __init__(self, path: Path, identity: str = "") -> None:
        self.path = path
        self.identity = identity
        self.notes: list[str] = []
        self.carried: tuple[int, int] | None = None
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.exists():
            try:
                _check(path, identity)
            except _Unusable as e:
                aside = _set_aside(path, e.why)
                self.carried = e.counters
                self.notes.append(f"state file {path.name} set aside as {aside.name}: {e}")
        self._con = _connect(path)
        with self._con:
            self._con.executescript(_SCHEMA)
            self._con.execute(f"PRAGMA user_version = {VERSION}")
            if identity:
                self._con.execute("INSERT OR IGNORE INTO meta VALUES ('identity', ?)", (identity,))
        self._tc_n = int(self._con.execute("SELECT COALESCE(MAX(n), 0) FROM telecommands")
                         .fetchone()[0])  # fmt: skip

    def close(self) -> None:
        self._con.close()

    def settings(self) -> dict[str, Any]:
        """The durability settings in force (journal mode, synchronous level, version)."""
        return {
            name: self._con.execute(f"PRAGMA {name}").fetchone()[0]
            for name in ("journal_mode", "synchronous", "user_version")
        }

    def commit(
        self, core: ExecutiveCore, rows: Iterable[Row] = (), settled: Iterable[int] = ()
    ) -> None:
        """Writes the core's state, its new telecommand answers, new telemetry `rows` and
        drops `settled` (delivered or dropped) telemetry, in one transaction."""
        saved = Saved(
            progress=core.progress, arm=core.arm, seq=core.seq, arm_ids=core.arm_ids,
            reads=core.reads,
        )  # fmt: skip
        world = msgspec.json.encode(world_snapshot(core.model))
        faults = msgspec.json.encode(core.faults.messages())
        answers = list(core.tc_memory.new)
        n = self._tc_n
        with self._con:
            self._con.execute(
                "INSERT OR REPLACE INTO executive VALUES (1, ?, ?, ?)",
                (msgspec.json.encode(saved), world, faults),
            )
            for tc_id, (digest, code, message) in answers:
                n += 1
                self._con.execute(
                    "INSERT OR REPLACE INTO telecommands VALUES (?, ?, ?, ?, ?)",
                    (tc_id, n, digest, code, message),
                )
            if answers:
                limit = n - type(core.tc_memory).LIMIT
                self._con.execute("DELETE FROM telecommands WHERE n <= ?", (limit,))
            self._con.executemany("INSERT OR REPLACE INTO outbox VALUES (?, ?, ?)", rows)
            self._con.executemany("DELETE FROM outbox WHERE seq = ?", ((s,) for s in settled))
        self._tc_n = n
        del core.tc_memory.new[: len(answers)]

    def save(self, core: ExecutiveCore) -> None:
        """`commit` without telemetry."""
        self.commit(core)

    def load(self, core: ExecutiveCore) -> bool:
        """Restores a saved state into `core`; False when there is none (counters of a file
        set aside are still carried over)."""
        row = self._con.execute("SELECT saved, world, faults FROM executive").fetchone()
        if row is None:
            if self.carried is not None:
                core.seq, core.arm_ids = self.carried
            return False
        saved = msgspec.json.decode(row[0], type=Saved)
        core.progress, core.arm = saved.progress, saved.arm
        core.seq, core.arm_ids, core.reads = saved.seq, saved.arm_ids, saved.reads
        core.model = state_from_snapshot(
            core.model, msgspec.json.decode(row[1], type=msgs.WorldSnapshot)
        )
        for f in msgspec.json.decode(row[2], type=tuple[msgs.Fault, ...]):
            core.faults.record(f, core.model)
        for tc_id, digest, code, message in self._con.execute(
            "SELECT id, digest, code, message FROM telecommands ORDER BY n"
        ):
            core.tc_memory.answers[tc_id] = (digest, code, message)
        return True

    def outbox(self) -> list[Row]:
        """Telemetry written but not known to be delivered, in seq order."""
        return [
            (int(s), str(k), bytes(p))
            for s, k, p in self._con.execute("SELECT seq, key, payload FROM outbox ORDER BY seq")
        ]


def _connect(path: Path) -> sqlite3.Connection:
    con = sqlite3.connect(path)
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA synchronous=FULL")
    return con


def _check(path: Path, identity: str) -> None:
    """Raises `_Unusable` (why, detail) for a file not to use, `StoreError` for a newer one."""
    try:
        con = sqlite3.connect(path)
    except sqlite3.Error as e:
        raise _Unusable("corrupt", f"cannot be opened ({e})") from e
    try:
        version = int(con.execute("PRAGMA user_version").fetchone()[0])
        if version > VERSION:
            raise StoreError(
                f"{path}: state file of schema version {version}, written by a newer "
                f"executive (this one reads version {VERSION}); move it away to start afresh"
            )
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if version == 0:
            if "executive" not in tables:
                return  # empty
            raise _Unusable("unversioned", "written before state files had a version",
                            _old_counters(con))  # fmt: skip
        if version < VERSION:
            raise _Unusable(
                f"v{version}", f"schema version {version}, this executive reads {VERSION}"
            )
        if con.execute("PRAGMA quick_check").fetchone()[0] != "ok":
            raise _Unusable("corrupt", "damaged (integrity check failed)")
        _check_content(con, identity)
    except sqlite3.DatabaseError as e:
        raise _Unusable("corrupt", f"damaged ({e})") from e
    finally:
        con.close()


def _check_content(con: sqlite3.Connection, identity: str) -> None:
    meta = dict(con.execute("SELECT key, value FROM meta").fetchall())
    row = con.execute("SELECT saved, world, faults FROM executive").fetchone()
    counters = None
    if row is not None:
        try:
            saved = msgspec.json.decode(row[0], type=Saved)
            msgspec.json.decode(row[1], type=msgs.WorldSnapshot)
            msgspec.json.decode(row[2], type=tuple[msgs.Fault, ...])
        except msgspec.MsgspecError as e:
            raise _Unusable("corrupt", f"its saved state cannot be read ({e})") from e
        counters = (saved.seq, saved.arm_ids)
    theirs = meta.get("identity")
    if identity and theirs is not None and theirs != identity:
        raise _Unusable("foreign", f"it belongs to {theirs.split('#')[0]!r}", counters)


def _old_counters(con: sqlite3.Connection) -> tuple[int, int] | None:
    try:
        seq, progress = con.execute("SELECT seq, progress FROM executive").fetchone()
        dispatches = int(json.loads(progress).get("dispatches", 0))
        return int(seq) + UNVERSIONED_SEQ_MARGIN, dispatches
    except (sqlite3.Error, TypeError, ValueError):
        return None


def _set_aside(path: Path, why: str) -> Path:
    """Renames the file (and its WAL files) to the first free `<file>.<why>-<n>`."""
    n = 1
    while (aside := path.with_name(f"{path.name}.{why}-{n}")).exists():
        n += 1
    path.rename(aside)
    for suffix in ("-wal", "-shm"):
        side = path.with_name(path.name + suffix)
        if side.exists():
            side.rename(aside.with_name(aside.name + suffix))
    return aside
