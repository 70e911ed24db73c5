"""The one canonical byte form of a command, and the MAC over it (docs/security.md).

A signed command is a JSON object with `auth: {spi, seq, mac}`. Its canonical bytes are

    json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
               allow_nan=False).encode("ascii")

that is: no whitespace; object keys sorted by Unicode code point; every non-ASCII
character written as a lower-case `\\uXXXX` escape (a surrogate pair above U+FFFF), so the
bytes are pure ASCII; integers in decimal, of any size (a 64-bit `seq` stays exact);
floats as Python's `repr` (the shortest decimal that reads back to the same double, such
as `0.1`, `1700000000.25`, `1e-07`); no NaN or infinity.

The MAC input is the canonical bytes of the three-element array

    ["oos.auth/1", <namespace>, <the command with auth.mac removed>]

so that `spi` and `seq` are covered by the MAC, and a command signed for `oos/servicer1`
does not verify at `oos/servicer2`. The MAC is HMAC-SHA-256 with the SA's 32-byte key,
written as 64 lower-case hex digits.

The wire form of a signed command is its canonical bytes (mac included). The receiver
re-encodes what it parsed and refuses a payload that is not byte-for-byte canonical, so
two different payloads never verify as the same command: no spaces, escapes, duplicate
keys or number spellings to play with.
"""

from __future__ import annotations

import hashlib
import hmac
import json
from collections.abc import Mapping
from typing import Any

__all__ = [
    "AUTH_CONTEXT",
    "MAC_HEX_LENGTH",
    "canonical_bytes",
    "compute_mac",
    "mac_input",
    "without_mac",
]

AUTH_CONTEXT = "oos.auth/1"
"""First element of the MAC input: the version of this recipe (domain separation)."""

MAC_HEX_LENGTH = 64
"""HMAC-SHA-256 is 32 bytes: 64 hex digits on the wire."""

_ENCODER = json.JSONEncoder(
    sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False
)


def canonical_bytes(value: Any) -> bytes:
    """The canonical JSON bytes of a JSON value (see the module docstring).

    Raises ValueError for NaN or infinity and TypeError for a value JSON cannot hold.
    """
    return _ENCODER.encode(value).encode("ascii")


def without_mac(command: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of `command` whose `auth` lacks `mac` (what the MAC covers)."""
    out = dict(command)
    auth = out.get("auth")
    if isinstance(auth, Mapping):
        out["auth"] = {k: v for k, v in auth.items() if k != "mac"}
    return out


def mac_input(command: Mapping[str, Any], ns: str) -> bytes:
    """The bytes the MAC is computed over: canonical `["oos.auth/1", ns, command - mac]`."""
    return canonical_bytes([AUTH_CONTEXT, ns, without_mac(command)])


def compute_mac(key: bytes, command: Mapping[str, Any], ns: str) -> bytes:
    """HMAC-SHA-256 of `mac_input(command, ns)` under `key` (32 raw bytes)."""
    return hmac.digest(key, mac_input(command, ns), hashlib.sha256)
