"""The receiver's security-association database: keys from key files, windows in SQLite.

    sadb = SecurityAssociationDB.from_files([Path("keys/")], Path("state/sa.sqlite"))
    verdict = sadb.verify(payload, "oos/servicer1")
    if not verdict.ok:
        reply Ack(code=verdict.code, message=verdict.message)

`verify` is `checks.verify_signed`, the one implementation of the order of `verdict.py`:
known SPI, then the MAC (computed with the SA's key), then the sequence number against
the window, then the role. This module is its window seam: the window moves only for a
command whose MAC verified, so unauthenticated traffic can never move it (and so never
make a genuine command look replayed). The new window is committed (SQLite,
`synchronous=FULL`) before `verify` returns OK, so the command acts only after its
sequence number is on disk: a restart, a `kill -9` or a power cut right after never lets
the same command in again.

An authentic, fresh command beyond its role (FORBIDDEN) still uses up its sequence
number: every authentic number is accepted once, whatever the verdict.

Thread-safe: the window update of one command is one transaction under a lock, and
`BEGIN IMMEDIATE` re-reads the row, so even two processes sharing the file cannot both
accept one number.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from oos.security.checks import Refusal, WindowStep, verify_signed
from oos.security.keys import SecurityAssociation, load_key_files
from oos.security.store import StateDB, transaction
from oos.security.verdict import Verdict
from oos.security.window import DEFAULT_WINDOW, ReplayWindow

__all__ = ["SecurityAssociationDB"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS sa_window (
    spi INTEGER PRIMARY KEY,
    size INTEGER NOT NULL,
    highest TEXT NOT NULL,
    bitmap TEXT NOT NULL,
    accepted INTEGER NOT NULL,
    updated_at REAL NOT NULL
)
"""


class SecurityAssociationDB(StateDB):
    """Verifies signed commands against known SAs and durable anti-replay windows."""

    def __init__(
        self,
        associations: Mapping[int, SecurityAssociation],
        state_path: Path,
        window: int = DEFAULT_WINDOW,
        clock: Callable[[], float] = time.time,
        key_sources: Iterable[Path] = (),
    ) -> None:
        ReplayWindow(size=window)  # validate the size now, not at the first command
        self._sas = dict(associations)
        self._window = window
        self._clock = clock
        self._sources = list(key_sources)
        super().__init__(state_path, _SCHEMA)
        self._lock = threading.Lock()

    @classmethod
    def from_files(
        cls,
        key_sources: Iterable[Path],
        state_path: Path,
        window: int = DEFAULT_WINDOW,
        clock: Callable[[], float] = time.time,
    ) -> SecurityAssociationDB:
        """Load every key file named (files, or directories of `*.key.json`)."""
        sources = list(key_sources)
        return cls(load_key_files(sources), state_path, window, clock, sources)

    def reload(self) -> None:
        """Re-read the key files (a rotation added or retired a key); windows are kept."""
        self._sas = load_key_files(self._sources)

    @property
    def associations(self) -> Mapping[int, SecurityAssociation]:
        """The SAs by SPI."""
        return dict(self._sas)

    def verify(
        self, payload: bytes | bytearray | memoryview | Mapping[str, Any], ns: str
    ) -> Verdict:
        """Decide on one command addressed to namespace `ns` (see the module docstring).

        `payload` is the wire bytes (checked to be canonical) or an already parsed object.
        """
        return verify_signed(payload, ns, self._sas, self._clock(), self._advance)

    def window(self, spi: int) -> ReplayWindow:
        """The stored window of `spi` (empty if nothing was accepted yet)."""
        with self._lock:
            return self._read(spi)

    def _advance(self, spi: int, step: WindowStep) -> Refusal | None:
        """Apply `step` to the stored window of `spi`; the new window is committed (one
        transaction under the lock) before this returns None."""
        with self._lock, transaction(self._conn):
            after = step(self._read(spi))
            if not isinstance(after, ReplayWindow):
                return after
            self._write(spi, after)
        return None

    def _read(self, spi: int) -> ReplayWindow:
        row = self._conn.execute(
            "SELECT size, highest, bitmap FROM sa_window WHERE spi = ?", (spi,)
        ).fetchone()
        if row is None:
            return ReplayWindow(size=self._window)
        size, highest, bitmap = row
        stored = {"size": size, "highest": highest, "bitmap": bitmap}
        return ReplayWindow.from_record(stored).resized(self._window)

    def _write(self, spi: int, win: ReplayWindow) -> None:
        stored = win.to_record()
        self._conn.execute(
            "INSERT INTO sa_window (spi, size, highest, bitmap, accepted, updated_at) "
            "VALUES (?, ?, ?, ?, 1, ?) ON CONFLICT(spi) DO UPDATE SET size = excluded.size, "
            "highest = excluded.highest, bitmap = excluded.bitmap, "
            "accepted = accepted + 1, updated_at = excluded.updated_at",
            (spi, stored["size"], stored["highest"], stored["bitmap"], self._clock()),
        )
