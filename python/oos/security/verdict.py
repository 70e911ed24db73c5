"""The verdict on a signed command, and the checks that need no state.

`checks.verify_signed` (run by `SecurityAssociationDB.verify` and by the replay of a
recording) runs, in this order, and stops at the first failure:

1. parse: a JSON object (else FORMAT_ERROR), sent in its canonical form (else
   UNAUTHENTICATED);
2. `auth` present and well-formed: `{spi, seq, mac}`, integers and 64 hex digits (else
   UNAUTHENTICATED);
3. known SPI, valid now (else UNAUTHENTICATED);
4. MAC, compared in constant time (else UNAUTHENTICATED);
5. sequence number against the window, and the new window committed to disk (else
   REPLAYED; an exhausted SA is UNAUTHENTICATED, a new key is needed);
6. role grants the action (else FORBIDDEN).

Steps 1 and 2 are here, as pure functions; `checks` runs them and 3 to 6.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from oos.msgs.codes import ReplyCode
from oos.security.canonical import canonical_bytes
from oos.security.keys import SPI_MAX
from oos.security.roles import Role
from oos.security.window import SEQ_MAX

__all__ = ["MAX_PAYLOAD", "AuthFields", "Verdict", "parse_signed", "read_auth"]

MAX_PAYLOAD = 1 << 20
"""Longest signed payload read (bytes); a goal is a few hundred."""

_MAC_HEX = re.compile(r"^[0-9a-f]{64}$")
_AUTH_KEYS = {"spi", "seq", "mac"}


@dataclass(frozen=True)
class Verdict:
    """What the receiver decided about one command, and why.

    `code` is the `ReplyCode` to answer with (OK when the command may act). `command` is
    the parsed command (with its `auth`) once it could be read. `spi`, `seq`, `role`,
    `label` and `action` are filled in as far as the checks got.
    """

    code: ReplyCode
    message: str
    command: dict[str, Any] | None = field(default=None, repr=False)
    spi: int | None = None
    seq: int | None = None
    role: Role | None = None
    label: str = ""
    action: str | None = None

    @property
    def ok(self) -> bool:
        """True when the command is authentic, fresh and within its role."""
        return self.code is ReplyCode.OK


class AuthFields(NamedTuple):
    """The `auth` of a command, checked for shape (not yet for truth)."""

    spi: int
    seq: int
    mac: bytes


def parse_signed(payload: bytes | bytearray | memoryview) -> dict[str, Any] | Verdict:
    """The command object of a wire payload, or the Verdict refusing it.

    A payload must be a JSON object written exactly as its canonical bytes: the receiver
    re-encodes what it read and compares, so no other spelling of the same command exists.
    """
    data = bytes(payload)
    if len(data) > MAX_PAYLOAD:
        return Verdict(
            ReplyCode.FORMAT_ERROR, f"payload of {len(data)} bytes exceeds {MAX_PAYLOAD}"
        )
    try:
        command = json.loads(data)
    except (ValueError, RecursionError) as e:  # JSONDecodeError and UnicodeDecodeError
        return Verdict(ReplyCode.FORMAT_ERROR, f"malformed JSON: {e}")
    if not isinstance(command, dict):
        return Verdict(ReplyCode.FORMAT_ERROR, "a command is a JSON object")
    try:
        canonical = canonical_bytes(command)
    except (ValueError, RecursionError) as e:  # NaN or infinity
        return Verdict(ReplyCode.FORMAT_ERROR, f"not plain JSON: {e}", command)
    if canonical != data:
        return Verdict(
            ReplyCode.UNAUTHENTICATED,
            "not in canonical form: a signed command is sent as its canonical JSON bytes "
            "(sorted keys, no spaces, ASCII; docs/security.md)",
            command,
        )
    return command


def read_auth(command: Mapping[str, Any]) -> AuthFields | Verdict:
    """The shape-checked `auth` of `command`, or the UNAUTHENTICATED verdict."""
    cmd = dict(command)
    auth = command.get("auth")
    if auth is None:
        return Verdict(
            ReplyCode.UNAUTHENTICATED,
            "missing auth: a command must carry auth {spi, seq, mac} (docs/security.md)",
            cmd,
        )

    def bad(why: str) -> Verdict:
        return Verdict(ReplyCode.UNAUTHENTICATED, f"malformed auth: {why}", cmd)

    if not isinstance(auth, Mapping):
        return bad("`auth` must be an object {spi, seq, mac}")
    if set(auth) != _AUTH_KEYS:
        extra, missing = set(auth) - _AUTH_KEYS, _AUTH_KEYS - set(auth)
        return bad(
            f"`auth` must have exactly spi, seq, mac (extra {sorted(extra)}, "
            f"missing {sorted(missing)})"
        )
    spi, seq, mac = auth["spi"], auth["seq"], auth["mac"]
    if type(spi) is not int or not 1 <= spi <= SPI_MAX:
        return bad(f"`auth.spi` must be an integer 1..{SPI_MAX}")
    if type(seq) is not int or not 1 <= seq <= SEQ_MAX:
        return bad("`auth.seq` must be an integer 1..2^64-1")
    if not isinstance(mac, str) or not _MAC_HEX.match(mac):
        return bad("`auth.mac` must be 64 lower-case hex digits (HMAC-SHA-256)")
    return AuthFields(spi, seq, bytes.fromhex(mac))
