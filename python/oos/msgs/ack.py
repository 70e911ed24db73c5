"""`Ack`: the one reply type of every queryable that takes a command.

`<ns>/tc` and `<ns>/arm/<arm>/cmd` both answer with an `Ack`, and a node that cannot read
a `StateRequest` answers with one too (as a Zenoh error reply), so every refusal on the
wire has the same shape: the command id and a code from `msgs.codes.ReplyCode`.
"""

from __future__ import annotations

from typing import ClassVar

from oos.msgs import validate as v
from oos.msgs.arm import ArmFeedback
from oos.msgs.base import Id, Message
from oos.msgs.codes import ReplyCode

__all__ = ["Ack"]


class Ack(Message, frozen=True, kw_only=True):
    """Did the receiver take command `id`, and if not, why (`code`, `message`).

    `id` echoes the command id; it is null only if the request was too broken to read
    one. For a REPLAYED arm command, `feedback` is the latest feedback of the first
    execution, so a sender that lost track (link loss) learns how it ended without
    running it again.
    """

    SCHEMA: ClassVar[str] = "oos.ack/1"
    schema: str = "oos.ack/1"
    id: Id | None
    code: ReplyCode
    message: str = ""
    feedback: ArmFeedback | None = None

    def _check(self) -> None:
        v.check_optional_id("id", self.id)
        if self.id is None and self.code == ReplyCode.OK:
            raise v.FieldError("id", "may be null only when the code is an error")
        if self.feedback is not None and self.feedback.id != self.id:
            raise v.FieldError("feedback", f"is for command {self.feedback.id!r}, not {self.id!r}")

    @property
    def ok(self) -> bool:
        """True when the command was accepted."""
        return self.code == ReplyCode.OK
