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

Two ways to keep the windows (`block`):

- exact (`block=None`, the telecommand gate): every accepted number commits the whole
  window (one fsync per command), and `BEGIN IMMEDIATE` re-reads the row, so even two
  processes sharing the file cannot both accept one number.
- block ceilings (`block=R`, the arm, whose commands come many a second): the exact window
  lives in memory; on disk is a ceiling C per SA, stored as the window "every number up to
  C is used" (highest C, every bit set). Accepting a number s above C first commits
  C = the last number of the block of s (`window.block_ceiling`), then acts: one fsync per
  R numbers. Every accepted number is <= the stored C before its command acts, so after a
  restart (or a crash, or a power cut) the window read back refuses all of them as
  REPLAYED, and the numbers up to C it never saw with them (burnt, never accepted). The
  sender starts a new block when the arm comes back (`Signer.new_block`). The ceiling
  never moves down. One process per file: two would each keep a window of their own, so
  the database holds the file's lock until `close` (SQLite's exclusive locking mode) and
  another opener fails once the busy timeout is over.

The stored form is the same table either way, and a file written in one mode is safe to
open in the other: with block ceilings the stored `highest` is read as C (every number up
to it used, even one an exact window had not seen), and a ceiling read as an exact window
refuses everything up to C.

Thread-safe: the window update of one command runs under a lock.
"""

from __future__ import annotations

import sqlite3
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from oos.security.checks import Refusal, WindowStep, verify_signed
from oos.security.keys import SecurityAssociation, load_key_files
from oos.security.store import StateDB, transaction
from oos.security.verdict import Verdict
from oos.security.window import DEFAULT_WINDOW, ReplayWindow, block_ceiling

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
# `accepted` counts the commits of the row: one per accepted number (exact), one per block
# (block ceilings).


class SecurityAssociationDB(StateDB):
    """Verifies signed commands against known SAs and durable anti-replay windows."""

    def __init__(
        self,
        associations: Mapping[int, SecurityAssociation],
        state_path: Path,
        window: int = DEFAULT_WINDOW,
        clock: Callable[[], float] = time.time,
        key_sources: Iterable[Path] = (),
        block: int | None = None,
    ) -> None:
        ReplayWindow(size=window)  # validate the size now, not at the first command
        if block is not None and block < 1:
            raise ValueError(f"block must be at least 1, got {block}")
        self._sas = dict(associations)
        self._window = window
        self._clock = clock
        self._sources = list(key_sources)
        self._block = block
        self._memory: dict[int, ReplayWindow] = {}  # block ceilings: the exact windows
        self._ceilings: dict[int, int] = {}  # block ceilings: the stored C of each SPI
        try:
            super().__init__(state_path, _SCHEMA)
        except ValueError as e:
            if block is not None and "locked" in str(e):
                raise ValueError(f"{e}: another process holds it (one arm per file)") from None
            raise
        if block is not None:
            try:
                self._hold_alone()
            except sqlite3.Error as e:
                self._conn.close()
                raise ValueError(f"{state_path}: {e}: another process holds it") from None
        self._lock = threading.Lock()

    @classmethod
    def from_files(
        cls,
        key_sources: Iterable[Path],
        state_path: Path,
        window: int = DEFAULT_WINDOW,
        clock: Callable[[], float] = time.time,
        block: int | None = None,
    ) -> SecurityAssociationDB:
        """Load every key file named (files, or directories of `*.key.json`)."""
        sources = list(key_sources)
        return cls(load_key_files(sources), state_path, window, clock, sources, block)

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
        """The window the next command of `spi` is checked against (empty if nothing was
        accepted yet): the stored one, or with block ceilings the exact one in memory."""
        with self._lock:
            return self._read(spi) if self._block is None else self._exact(spi)

    def _advance(self, spi: int, step: WindowStep) -> Refusal | None:
        """Apply `step` to the window of `spi`; what must be on disk for the new window is
        committed before this returns None (see the module docstring)."""
        if self._block is not None:
            return self._advance_block(spi, step, self._block)
        with self._lock, transaction(self._conn):
            after = step(self._read(spi))
            if not isinstance(after, ReplayWindow):
                return after
            self._write(spi, after)
        return None

    def _advance_block(self, spi: int, step: WindowStep, block: int) -> Refusal | None:
        """`_advance` with block ceilings: the step runs on the exact window in memory; a
        number above the stored ceiling first commits the ceiling of its block."""
        with self._lock:
            after = step(self._exact(spi))
            if not isinstance(after, ReplayWindow):
                return after
            if after.highest > self._ceilings[spi]:
                with transaction(self._conn):
                    stored = self._read(spi).highest  # never move it down
                    ceiling = max(block_ceiling(after.highest, block), stored)
                    self._write(spi, _used_up_to(ceiling, after.size))
                self._ceilings[spi] = ceiling
            self._memory[spi] = after
        return None

    def _exact(self, spi: int) -> ReplayWindow:
        """With block ceilings, the exact window of `spi` in memory; before its first command
        since the start, the one in which every number up to the stored ceiling is used."""
        held = self._memory.get(spi)
        if held is None:
            ceiling = self._read(spi).highest
            held = self._memory[spi] = _used_up_to(ceiling, self._window)
            self._ceilings[spi] = ceiling
        return held

    def _hold_alone(self) -> None:
        """With block ceilings, keep the file to this connection until `close`: two
        processes would each keep a window in memory and could both accept one number.
        SQLite's exclusive locking mode holds the write lock from the first transaction on;
        another opener waits for it (`store.BUSY_TIMEOUT_MS`), then fails."""
        self._conn.execute("PRAGMA locking_mode=EXCLUSIVE")
        with transaction(self._conn):
            pass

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


def _used_up_to(ceiling: int, size: int) -> ReplayWindow:
    """The stored form of a ceiling: the window in which every number up to it is used."""
    return ReplayWindow(size, ceiling, (1 << min(size, ceiling)) - 1)
