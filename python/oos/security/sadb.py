"""The receiver's security-association database: keys from key files, windows in SQLite.

    sadb = SecurityAssociationDB.from_files([Path("keys/")], Path("state/sa.sqlite"))
    verdict = sadb.verify(payload, "oos/servicer1")
    if not verdict.ok:
        reply Ack(code=verdict.code, message=verdict.message)

`verify` checks in the order of `verdict.py`: known SPI, then the MAC, then the sequence
number against the window, then the role. The window moves only for a command whose MAC
verified, so unauthenticated traffic can never move it (and so never make a genuine
command look replayed). The new window is committed (SQLite, `synchronous=FULL`) before
`verify` returns OK, so the command acts only after its sequence number is on disk: a
restart, a `kill -9` or a power cut right after never lets the same command in again.

An authentic, fresh command beyond its role (FORBIDDEN) still uses up its sequence
number: every authentic number is accepted once, whatever the verdict.

Thread-safe: the window update of one command is one transaction under a lock, and
`BEGIN IMMEDIATE` re-reads the row, so even two processes sharing the file cannot both
accept one number.
"""

from __future__ import annotations

import hmac
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from oos.msgs.codes import ReplyCode
from oos.security.canonical import canonical_bytes, compute_mac
from oos.security.keys import SecurityAssociation, load_key_files
from oos.security.roles import action_of, permits
from oos.security.store import StateDB, transaction
from oos.security.verdict import AuthFields, Verdict, parse_signed, read_auth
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
        if isinstance(payload, Mapping):
            command: dict[str, Any] = dict(payload)
            try:
                canonical_bytes(command)  # the MAC input must exist
            except (ValueError, TypeError) as e:
                return Verdict(ReplyCode.FORMAT_ERROR, f"not plain JSON: {e}", command)
        else:
            parsed = parse_signed(payload)
            if isinstance(parsed, Verdict):
                return parsed
            command = parsed
        auth = read_auth(command)
        if isinstance(auth, Verdict):
            return auth
        sa = self._sas.get(auth.spi)
        if sa is None:
            return self._refuse(ReplyCode.UNAUTHENTICATED, f"unknown SPI {auth.spi}", command, auth)
        unusable = sa.usable_at(self._clock())
        if unusable is not None:
            return self._refuse(ReplyCode.UNAUTHENTICATED, unusable, command, auth, sa)
        if not hmac.compare_digest(compute_mac(sa.key, command, ns), auth.mac):
            return self._refuse(
                ReplyCode.UNAUTHENTICATED,
                f"bad MAC for SPI {sa.spi}: the command was changed, signed with another "
                f"key, or signed for another namespace than {ns}",
                command,
                auth,
                sa,
            )
        refused = self._accept_seq(sa, auth.seq)
        if refused is not None:
            code, why = refused
            return self._refuse(code, why, command, auth, sa)
        action = action_of(command)
        if not permits(sa.role, action):
            what = _named(action)
            return self._refuse(
                ReplyCode.FORBIDDEN,
                f"role {sa.role} (SPI {sa.spi}) does not grant {what}",
                command,
                auth,
                sa,
                action,
            )
        return Verdict(
            ReplyCode.OK,
            f"authenticated: SPI {sa.spi} seq {auth.seq}, role {sa.role}",
            command,
            sa.spi,
            auth.seq,
            sa.role,
            sa.label,
            action,
        )

    def window(self, spi: int) -> ReplayWindow:
        """The stored window of `spi` (empty if nothing was accepted yet)."""
        with self._lock:
            return self._read(spi)

    def _accept_seq(self, sa: SecurityAssociation, seq: int) -> tuple[ReplyCode, str] | None:
        """Check `seq` against the window and commit the new window; None when accepted."""
        with self._lock, transaction(self._conn):
            win = self._read(sa.spi)
            if win.exhausted:
                return (
                    ReplyCode.UNAUTHENTICATED,
                    f"SPI {sa.spi} has accepted its last sequence number (2^64-1): "
                    f"a new key is needed",
                )
            check = win.check(seq)
            if not check.fresh:
                return ReplyCode.REPLAYED, f"{check.reason} (SPI {sa.spi})"
            self._write(sa.spi, win.accepted(seq))
        return None

    def _read(self, spi: int) -> ReplayWindow:
        row = self._conn.execute(
            "SELECT size, highest, bitmap FROM sa_window WHERE spi = ?", (spi,)
        ).fetchone()
        if row is None:
            return ReplayWindow(size=self._window)
        size, highest, bitmap = row
        return ReplayWindow(int(size), int(highest), int(bitmap, 16)).resized(self._window)

    def _write(self, spi: int, win: ReplayWindow) -> None:
        self._conn.execute(
            "INSERT INTO sa_window (spi, size, highest, bitmap, accepted, updated_at) "
            "VALUES (?, ?, ?, ?, 1, ?) ON CONFLICT(spi) DO UPDATE SET size = excluded.size, "
            "highest = excluded.highest, bitmap = excluded.bitmap, "
            "accepted = accepted + 1, updated_at = excluded.updated_at",
            (spi, win.size, str(win.highest), format(win.bitmap, "x"), self._clock()),
        )

    @staticmethod
    def _refuse(
        code: ReplyCode,
        message: str,
        command: dict[str, Any],
        auth: AuthFields,
        sa: SecurityAssociation | None = None,
        action: str | None = None,
    ) -> Verdict:
        return Verdict(
            code,
            message,
            command,
            auth.spi,
            auth.seq,
            None if sa is None else sa.role,
            "" if sa is None else sa.label,
            action,
        )


def _named(action: str | None, limit: int = 64) -> str:
    """`action` for a refusal's message, cut to `limit` characters: the message goes back
    in an Ack, which has a size limit of its own, and the action is the sender's text."""
    if action is None:
        return "this command (no action named)"
    if len(action) <= limit:
        return action
    return f"{action[:limit]}... ({len(action)} characters)"
