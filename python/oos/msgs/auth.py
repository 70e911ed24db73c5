"""`auth`: the signature a command carries (docs/security.md, "The signing recipe").

`{spi, seq, mac}`: the SPI of the security association that signed the command, its
sequence number (used once with that key), and the HMAC-SHA-256 over the canonical bytes
of the command without `mac`, plus the namespace it is meant for. The struct only reads
the field; whether it is true is `oos.security.SecurityAssociationDB.verify`'s job, which
checks the raw payload before anything decodes it as a message.
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from oos.msgs.base import Part

__all__ = ["Auth"]


class Auth(Part, frozen=True, kw_only=True):
    """A command's signature. A sender sets it with `oos.security.Signer`, never by hand."""

    spi: Annotated[int, msgspec.Meta(description="SPI of the signing SA.", ge=1, le=65535)]
    seq: Annotated[
        int,
        msgspec.Meta(
            description="Sequence number, 1..2^64-1, used once per SA.",
            ge=1,
            extra_json_schema={"maximum": 2**64 - 1},
        ),
    ]
    mac: Annotated[
        str,
        msgspec.Meta(
            description="HMAC-SHA-256, 64 lower-case hex digits.", pattern="^[0-9a-f]{64}$"
        ),
    ]
