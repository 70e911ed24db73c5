"""`oos replay --verify` of the authentication verdicts: re-derived from the recording.

An executive with authentication records, in its start input, the snapshot of its gate
(`tc_auth.TcGate.snapshot`: mode, its SAs without their keys, and each SA's window at
start), and after each telecommand and query its verdict (`exec/auth`). The replay runs
`tc_auth.judge`, the gate's own decision, with `RecordedVerifier` in place of the SA
database. Its `verify` is `oos.security.checks.verify_signed`, the one implementation of
the order `SecurityAssociationDB.verify` also runs (canonical form and `auth`, SPI known
and valid at the input's time, MAC, exhausted SA, window, role); this module gives only
its two seams: the windows, kept in memory from the snapshot on, and the MAC judge. So
every REPLAYED, FORBIDDEN and UNAUTHENTICATED is re-derived from the recorded payloads and
sequence numbers by the code that decided them onboard.

The MAC needs the key. With `oos replay --keys DIR`, each SA's key is checked against the
recorded check value and every MAC is computed again (`checks.mac_with_key`). Without,
the replay takes the recorded MAC outcome as given (a recorded "bad MAC" stays one) and
says so.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from oos.msgs.codes import ReplyCode
from oos.security.checks import Refusal, WindowStep, mac_with_key, verify_signed
from oos.security.keys import SecurityAssociation, load_key_files
from oos.security.roles import Role
from oos.security.verdict import Verdict
from oos.security.window import DEFAULT_WINDOW, ReplayWindow

__all__ = ["RecordedVerifier", "replay_verifier"]

_NO_KEY = bytes(32)  # stands in for a key the replay does not have (never used for a MAC)


class RecordedVerifier:
    """`SecurityAssociationDB.verify` over the recorded SAs, with in-memory windows.

    Set `now` (the input's time) and `recorded` (the recorded verdict, for the MAC outcome
    when the key is missing) before each `verify`."""

    def __init__(
        self,
        sas: Mapping[int, SecurityAssociation],
        windows: Mapping[int, ReplayWindow],
        keys: Mapping[int, bytes],
    ) -> None:
        self.sas = dict(sas)
        self.windows = dict(windows)
        self.keys = dict(keys)
        self.now = 0.0
        self.recorded: Mapping[str, Any] | None = None
        self.macs_checked = 0
        self.macs_taken = 0

    def verify(self, payload: bytes, ns: str) -> Verdict:
        """The verdict of `SecurityAssociationDB.verify`: the same `verify_signed`."""
        return verify_signed(payload, ns, self.sas, self.now, self._advance, self._mac_ok)

    def _advance(self, spi: int, step: WindowStep) -> Refusal | None:
        """The window seam: the recorded windows, moved in memory."""
        after = step(self.windows.get(spi, ReplayWindow(DEFAULT_WINDOW)))
        if not isinstance(after, ReplayWindow):
            return after
        self.windows[spi] = after
        return None

    def _mac_ok(
        self, sa: SecurityAssociation, command: dict[str, Any], ns: str, mac: bytes
    ) -> bool:
        """The MAC seam: computed with the key given for the SPI, else the recorded outcome."""
        key = self.keys.get(sa.spi)
        if key is not None:
            self.macs_checked += 1
            return mac_with_key(replace(sa, key=key), command, ns, mac)
        self.macs_taken += 1
        rec = self.recorded or {}
        failed = rec.get("code") == ReplyCode.UNAUTHENTICATED and str(
            rec.get("message", "")
        ).startswith("bad MAC")
        return not failed


def replay_verifier(
    snapshot: Mapping[str, Any], key_sources: Iterable[Path] = (), where: str = "the recording"
) -> RecordedVerifier | None:
    """The verifier of a recorded gate snapshot (None: the executive checked no signature).

    `key_sources` (key files or directories) give the keys to re-check MACs with; a key
    whose check value is not the recorded one is an error naming the SPI."""
    if not snapshot.get("verified"):
        return None
    sas: dict[int, SecurityAssociation] = {}
    checks: dict[int, str] = {}
    for entry in snapshot.get("sas", []):
        spi = int(entry["spi"])
        sas[spi] = SecurityAssociation(
            spi=spi, key=_NO_KEY, role=Role(entry["role"]), label=str(entry.get("label", "")),
            valid_from=entry.get("valid_from"), retire_at=entry.get("retire_at"),
        )  # fmt: skip
        checks[spi] = str(entry.get("check", ""))
    windows = {
        int(spi): ReplayWindow.from_record(w) for spi, w in snapshot.get("windows", {}).items()
    }
    keys: dict[int, bytes] = {}
    for spi, sa in load_key_files(list(key_sources)).items():
        if spi not in sas:
            continue
        if sa.check_value != checks[spi]:
            raise ValueError(
                f"{where}: the key given for SPI {spi} has check value {sa.check_value}, the "
                f"executive ran with {checks[spi]}: not the key it verified with"
            )
        keys[spi] = sa.key
    return RecordedVerifier(sas, windows, keys)
