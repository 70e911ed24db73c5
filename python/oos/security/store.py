"""SQLite settings for sequence-number state: every commit is on disk when it returns.

Both the receiver's windows and the sender's counters are small rows updated once per
command. What matters is that a commit survives a crash or a power cut the moment it
returns, because the command acts (or is sent) right after: WAL journal with
`synchronous=FULL` (the WAL is fsynced at every commit), one `BEGIN IMMEDIATE`
transaction per update (a second process waits for the write lock instead of reading a
stale row), and a busy timeout so that wait is bounded.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import TracebackType
from typing import Self

__all__ = ["StateDB", "open_state_db", "transaction"]

BUSY_TIMEOUT_MS = 5000


def open_state_db(path: Path, schema: str) -> sqlite3.Connection:
    """Open (creating) a state database with durable commits and apply `schema` (DDL)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        conn = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        conn.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
        conn.execute("PRAGMA journal_mode=WAL")  # a file system without shm keeps DELETE
        conn.execute("PRAGMA synchronous=FULL")
        with transaction(conn):
            for statement in _split(schema):
                conn.execute(statement)
    except sqlite3.DatabaseError as e:
        raise ValueError(f"{path}: not a usable state database: {e}") from None
    return conn


@contextmanager
def transaction(conn: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on an exception."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield conn
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    conn.execute("COMMIT")


class StateDB:
    """Owner of one state database at `state_path`: opened with `schema`, closed by
    `close()` or at the end of a `with` block (the signer and the SA database both are)."""

    def __init__(self, state_path: Path, schema: str) -> None:
        self.state_path = Path(state_path)
        self._conn = open_state_db(self.state_path, schema)

    def close(self) -> None:
        """Close the state database."""
        self._conn.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _split(schema: str) -> list[str]:
    return [s.strip() for s in schema.split(";") if s.strip()]
