"""The order of the checks on a signed command, in one place (`verify_signed`).

`verify_signed` runs the steps listed in `verdict.py`, in that order, and stops at the
first failure: canonical form and `auth` shape, SPI known and usable at `now`, MAC, the
SA not exhausted, the sequence number fresh in its window, the role granting the action.
Two receivers use it, and differ only at two seams:

- `advance(spi, step)`: where the window of an SA is read and the new one kept. The SA
  database (`sadb.SecurityAssociationDB`) reads and commits it in one SQLite transaction,
  committed before `advance` returns, so before `verify` can return OK; the replay of a
  recording (`oos.executive.recording.auth_replay`) keeps its windows in a dict.
- `mac_ok(sa, command, ns, mac)`: how the MAC is judged. `mac_with_key` computes it with
  the SA's key; a replay without the key takes the outcome the executive recorded.

The window moves only after the MAC was judged good, so unauthenticated traffic never
moves it. An authentic, fresh command beyond its role (FORBIDDEN) still uses up its
sequence number: every authentic number is accepted once, whatever the verdict.
"""

from __future__ import annotations

import hmac
from collections.abc import Callable, Mapping
from typing import Any

from oos.msgs.codes import ReplyCode
from oos.security.canonical import canonical_bytes, compute_mac
from oos.security.keys import SecurityAssociation
from oos.security.roles import action_of, permits
from oos.security.verdict import AuthFields, Verdict, parse_signed, read_auth
from oos.security.window import ReplayWindow

__all__ = ["Advance", "MacJudge", "Refusal", "WindowStep", "mac_with_key", "verify_signed"]

Refusal = tuple[ReplyCode, str]
"""A refusal's code and why."""

WindowStep = Callable[[ReplayWindow], "ReplayWindow | Refusal"]
"""From an SA's current window to the window after accepting the command, or a refusal."""

Advance = Callable[[int, WindowStep], "Refusal | None"]
"""Apply a step to the window of an SPI: keep the new window (durably, for the SA
database, before returning) and return None, or return the step's refusal unchanged."""

MacJudge = Callable[[SecurityAssociation, dict[str, Any], str, bytes], bool]
"""Is `mac` the MAC of `command` for namespace `ns` under the SA?"""


def mac_with_key(sa: SecurityAssociation, command: dict[str, Any], ns: str, mac: bytes) -> bool:
    """The MAC computed with the SA's key, compared in constant time."""
    return hmac.compare_digest(compute_mac(sa.key, command, ns), mac)


def verify_signed(
    payload: bytes | bytearray | memoryview | Mapping[str, Any],
    ns: str,
    sas: Mapping[int, SecurityAssociation],
    now: float,
    advance: Advance,
    mac_ok: MacJudge = mac_with_key,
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
    sa = sas.get(auth.spi)
    if sa is None:
        return _refuse(ReplyCode.UNAUTHENTICATED, f"unknown SPI {auth.spi}", command, auth)
    unusable = sa.usable_at(now)
    if unusable is not None:
        return _refuse(ReplyCode.UNAUTHENTICATED, unusable, command, auth, sa)
    if not mac_ok(sa, command, ns, auth.mac):
        return _refuse(
            ReplyCode.UNAUTHENTICATED,
            f"bad MAC for SPI {sa.spi}: the command was changed, signed with another "
            f"key, or signed for another namespace than {ns}",
            command,
            auth,
            sa,
        )
    refused = advance(sa.spi, lambda win: _next_window(win, sa.spi, auth.seq))
    if refused is not None:
        code, why = refused
        return _refuse(code, why, command, auth, sa)
    action = action_of(command)
    if not permits(sa.role, action):
        return _refuse(
            ReplyCode.FORBIDDEN,
            f"role {sa.role} (SPI {sa.spi}) does not grant {_named(action)}",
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


def _next_window(win: ReplayWindow, spi: int, seq: int) -> ReplayWindow | Refusal:
    """The window after accepting `seq`, or why it cannot be: exhausted SA, or not fresh."""
    if win.exhausted:
        return (
            ReplyCode.UNAUTHENTICATED,
            f"SPI {spi} has accepted its last sequence number (2^64-1): a new key is needed",
        )
    check = win.check(seq)
    if not check.fresh:
        return ReplyCode.REPLAYED, f"{check.reason} (SPI {spi})"
    return win.accepted(seq)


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
