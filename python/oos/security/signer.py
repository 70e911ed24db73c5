"""Signing commands: the pure recipe, and a sender that never reuses a sequence number.

    signer = Signer.from_key_file(Path("keys/operator.key.json"))
    payload = signer.sign_bytes({"kind": "abort", "schema": "oos.tc/2", "id": "c-3"},
                                "oos/servicer1")
    session.get(keys.tc(), payload=payload)

`Signer` reserves each sequence number in its own SQLite file, committed to disk, before
it returns the signed command, so a ground station that crashes and restarts never sends a
number twice (the receiver would refuse it as REPLAYED). The next number is
`max(last + 1, microseconds since the epoch)` when a clock is given (the default; with
`reserve` > 1, the first number of the next block from there): a
ground station that lost its state file still moves ahead of every number it used before,
as long as its clock is not set back. At 2^64-1 the signer refuses: a new key is needed.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import msgspec

from oos.security.canonical import canonical_bytes, compute_mac
from oos.security.keys import SecurityAssociation, load_key_file
from oos.security.store import StateDB, transaction
from oos.security.window import SEQ_MAX, block_ceiling, block_start

__all__ = ["SequenceExhausted", "Signer", "as_object", "default_state_path", "sign"]

_SCHEMA = """
CREATE TABLE IF NOT EXISTS signer_seq (
    spi INTEGER PRIMARY KEY,
    last TEXT NOT NULL
)
"""


class SequenceExhausted(ValueError):
    """The SA has used every sequence number; a new key (SPI) is needed."""


def as_object(msg: msgspec.Struct) -> dict[str, Any]:
    """A wire message (msgspec struct) as the JSON object that gets signed."""
    obj = json.loads(msgspec.json.encode(msg))
    if not isinstance(obj, dict):
        raise TypeError(f"{type(msg).__name__} does not encode as a JSON object")
    return obj


def sign(command: Mapping[str, Any], sa: SecurityAssociation, ns: str, seq: int) -> dict[str, Any]:
    """`command` with `auth: {spi, seq, mac}` for namespace `ns` (a replaced `auth`, if any).

    The MAC is HMAC-SHA-256 over `canonical.mac_input`; send `canonical_bytes` of the
    result. Pure: the caller guarantees `seq` was never used with this SA (`Signer` does).
    """
    if type(seq) is not int or not 1 <= seq <= SEQ_MAX:
        raise ValueError(f"seq must be an integer 1..2^64-1, got {seq!r}")
    out = {k: v for k, v in command.items() if k != "auth"}
    out["auth"] = {"spi": sa.spi, "seq": seq}
    out["auth"]["mac"] = compute_mac(sa.key, out, ns).hex()
    return out


def default_state_path(key_file: Path) -> Path:
    """Where a signer keeps its counter by default: next to the key, `<key>.seq.sqlite`."""
    key_file = Path(key_file)
    return key_file.with_name(key_file.name + ".seq.sqlite")


class Signer(StateDB):
    """Signs commands with one SA, persisting each sequence number before it is used.

    `reserve` > 1 reserves numbers in blocks (one commit per block): for a sender that
    signs often, such as the executive on the arm link. A block is aligned, from
    `b*reserve + 1` to `(b+1)*reserve`, the blocks of a receiver that commits one ceiling
    per block (`SecurityAssociationDB(block=reserve)`); `new_block` moves to the next one.
    Two processes sharing one state file still never share a number, but with blocks their
    numbers interleave far apart and the receiver may refuse the older ones as below its
    window: one process per key.
    """

    def __init__(
        self,
        sa: SecurityAssociation,
        state_path: Path,
        clock: Callable[[], float] | None = time.time,
        reserve: int = 1,
    ) -> None:
        if reserve < 1:
            raise ValueError(f"reserve must be at least 1, got {reserve}")
        self.sa = sa
        super().__init__(state_path, _SCHEMA)
        self._clock = clock
        self._reserve = reserve
        self._next = 1  # next number of the block reserved on disk, up to self._end
        self._end = 0
        self._lock = threading.Lock()

    @classmethod
    def from_key_file(
        cls,
        key_file: Path,
        state_path: Path | None = None,
        clock: Callable[[], float] | None = time.time,
        reserve: int = 1,
    ) -> Signer:
        """A signer for the SA in `key_file` (state next to it unless `state_path`)."""
        state = state_path or default_state_path(key_file)
        return cls(load_key_file(key_file), state, clock, reserve)

    @property
    def last_seq(self) -> int:
        """The last number reserved on disk (0 if none); with `reserve` > 1 the numbers of
        the current block after the last one signed are reserved but not yet used."""
        with self._lock:
            return self._last()

    def next_seq(self) -> int:
        """A number never handed out before; it is reserved on disk when this returns.

        Reserves `reserve` numbers per commit: a block costs one fsync, and after a
        restart (or `new_block`) the unused rest of a block is skipped (the receiver
        accepts the jump).
        """
        with self._lock:
            if self._next <= self._end:
                self._next += 1
                return self._next - 1
            floor = int(self._clock() * 1_000_000) if self._clock is not None else 0
            with transaction(self._conn):
                last = self._last()
                if last >= SEQ_MAX:
                    raise SequenceExhausted(
                        f"SPI {self.sa.spi} has used its last sequence number (2^64-1): "
                        f"make a new key (oos keys new) and retire this one"
                    )
                start = block_start(max(last + 1, floor), self._reserve)
                end = block_ceiling(start, self._reserve)
                self._store(end)
            self._next, self._end = start + 1, end
            return start

    def advance_to(self, last: int) -> None:
        """Make `last` the last number used, if it is ahead (never moves back).

        For a ground station that lost its state without a clock to recover from. It
        touches only this counter: no key, no other state.
        """
        if type(last) is not int or not 0 <= last <= SEQ_MAX:
            raise ValueError(f"last must be an integer 0..2^64-1, got {last!r}")
        with self._lock, transaction(self._conn):
            if last > self._last():
                self._store(last)
                self._next, self._end = 1, 0  # the block in memory is behind: drop it

    def new_block(self) -> None:
        """Drop the rest of the current block: the next number is the first of a new block
        (reserved with one commit when it is taken). For a receiver with block ceilings
        that came back from a restart, or refused a number as REPLAYED: it refuses every
        number up to the end of the last block it accepted one of."""
        with self._lock:
            self._next, self._end = 1, 0

    def sign(self, command: Mapping[str, Any], ns: str) -> dict[str, Any]:
        """`command` signed for `ns` with a fresh sequence number."""
        return sign(command, self.sa, ns, self.next_seq())

    def sign_bytes(self, command: Mapping[str, Any] | msgspec.Struct, ns: str) -> bytes:
        """The wire payload: the canonical bytes of `command` signed for `ns`."""
        obj = as_object(command) if isinstance(command, msgspec.Struct) else command
        return canonical_bytes(self.sign(obj, ns))

    def _store(self, last: int) -> None:
        self._conn.execute(
            "INSERT INTO signer_seq (spi, last) VALUES (?, ?) "
            "ON CONFLICT(spi) DO UPDATE SET last = excluded.last",
            (self.sa.spi, str(last)),
        )

    def _last(self) -> int:
        row = self._conn.execute(
            "SELECT last FROM signer_seq WHERE spi = ?", (self.sa.spi,)
        ).fetchone()
        return 0 if row is None else int(row[0])
