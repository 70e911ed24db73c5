"""The executive's signature on everything it sends the arm (docs/security.md).

    link = ArmLink.from_key_file(Path("keys/onboard/arm.key.json"), state_db, ns)
    payload = link.payload(output, unsigned)     # the wire bytes of a command/stop/read

Every `Dispatch`, `StopArm` and `QueryArmState` of the core leaves signed with the onboard
security association: `auth {spi, seq, mac}` over the canonical bytes and the namespace,
sent as those canonical bytes. Signing happens here, in the node's I/O, at the moment of
sending: the core's decisions and the recording (`output_record`) stay unsigned and
deterministic, so `oos replay --verify` compares the same bytes whatever the sequence
numbers were, and a resend of one command (same id) gets a fresh sequence number, so the
arm answers it from its command memory (REPLAYED with the first run's feedback) rather
than refusing a reused signature.

The sequence numbers come from a `Signer` that reserves them in aligned blocks of
`RESERVE` (one fsync per block, not per request), in `arm_seq_path`: next to `--state-db`
when the executive has one, else next to the key file. A restart skips the unused rest of
a block; the arm's window accepts the jump.

The arm keeps the same blocks (docs/security.md, "Block ceilings"): it commits the end of
the block of the first number it accepts in it, and after its own restart refuses every
number up to there. So the link starts a new block (`new_block`, one commit at the next
request) whenever the arm's presence comes back (`arm_back`) and whenever the arm refuses a
number as REPLAYED (`on_reply`): the first request after that is accepted.

Without a key (`--insecure`, lab only) requests go out unsigned, and an arm that verifies
refuses them.
"""

from __future__ import annotations

import logging
from pathlib import Path

from oos import msgs
from oos.executive.node.core import Dispatch, QueryArmState, StopArm
from oos.security.keys import load_key_file
from oos.security.roles import Role
from oos.security.signer import Signer, default_state_path
from oos.security.window import BLOCK

__all__ = ["RESERVE", "ArmLink", "arm_seq_path"]

log = logging.getLogger("oos.exec")

RESERVE = BLOCK
"""Sequence numbers reserved per commit, the arm's block: a goal of 20 steps costs one
fsync, not 60, at either end."""

ArmRequest = Dispatch | StopArm | QueryArmState


def arm_seq_path(key_file: Path, state_db: Path | None) -> Path:
    """Where the arm link's signer keeps its counter (see the module docstring)."""
    if state_db is not None:
        return state_db.with_name(state_db.name + ".arm-seq.sqlite")
    return default_state_path(key_file)


class ArmLink:
    """Turns a request of the core into its wire payload, signed when there is a key."""

    def __init__(self, signer: Signer | None, ns: str) -> None:
        self.signer = signer
        self.ns = ns

    @classmethod
    def from_key_file(cls, key_file: Path, state_db: Path | None, ns: str) -> ArmLink:
        """A link signing with the SA of `key_file`; raises ValueError naming the file when
        it is not an `onboard` key (the arm would refuse every request FORBIDDEN)."""
        sa = load_key_file(Path(key_file))
        if sa.role is not Role.ONBOARD:
            raise ValueError(
                f"{key_file}: role {sa.role}: the arm link needs an onboard key "
                f"(oos keys new --role onboard)"
            )
        return cls(Signer(sa, arm_seq_path(Path(key_file), state_db), reserve=RESERVE), ns)

    def payload(self, request: ArmRequest, unsigned: bytes) -> bytes:
        """The bytes to send for `request`; `unsigned` is its recorded encoding.

        Raises ValueError (the SA's last number is used: a new key is needed) or
        sqlite3.Error / OSError (the counter cannot be written): nothing may go out then.
        """
        if self.signer is None:
            return unsigned
        if isinstance(request, Dispatch):
            return self.signer.sign_bytes(request.command, self.ns)
        if isinstance(request, StopArm):
            return self.signer.sign_bytes(request.stop, self.ns)
        return self.signer.sign_bytes(request.request, self.ns)

    def arm_back(self) -> None:
        """The arm's presence came back (it may have restarted): start a new block."""
        if self.signer is not None:
            self.signer.new_block()

    def on_reply(self, data: bytes) -> None:
        """An answer of the arm to a request (an Ack, from an ordinary or error reply): a
        number refused as REPLAYED (a window's refusal carries no feedback) starts a new
        block. Anything else, or what does not decode, changes nothing here."""
        if self.signer is None or b"REPLAYED" not in data:  # most replies: no decoding
            return
        try:
            ack = msgs.decode(data, msgs.Ack)
        except msgs.DecodeError:
            return
        if ack.code is msgs.ReplyCode.REPLAYED and ack.feedback is None:
            log.warning("the arm refused a sequence number as REPLAYED: new block of numbers")
            self.signer.new_block()

    def describe(self) -> str:
        """One line for the log: how the arm link is protected."""
        if self.signer is None:
            return "INSECURE: arm requests go out unsigned (lab only)"
        sa = self.signer.sa
        return (
            f"arm requests signed with SPI {sa.spi} ({sa.role}), counter {self.signer.state_path}"
        )

    def close(self) -> None:
        if self.signer is not None:
            self.signer.close()
