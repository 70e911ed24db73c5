"""The one table of reply codes (msgs/README.md).

Every reply on the wire (`Ack` on `<ns>/tc` and `<ns>/arm/<arm>/cmd`, the code of an
`ArmFeedback`, the code a `DecodeError` carries) takes its code from this table, so a
ground station or arm driver needs to handle exactly these ten words.

The codes are a `StrEnum` whose values equal their names: the JSON reads `"code": "BUSY"`,
not a number a reader has to look up, and Python code can still compare with `is`.
"""

from __future__ import annotations

from enum import StrEnum, unique

__all__ = ["ReplyCode"]


@unique
class ReplyCode(StrEnum):
    """Why a request was or was not carried out. Values equal names, as they go on the wire."""

    OK = "OK"
    """Accepted (a command) or done (a feedback that succeeded)."""

    FORMAT_ERROR = "FORMAT_ERROR"
    """The payload is not a message of the expected type: not JSON, a wrong JSON type, an
    unknown or missing field, an unknown `kind`/`op` tag or enum word."""

    VALIDATION_ERROR = "VALIDATION_ERROR"
    """Well-formed, but a value is out of its range: a cell that is not 3 integers, an angle
    that is not a multiple of 90, an empty id, progress outside 0..1, an unknown schema
    version, fields that contradict each other."""

    UNAUTHENTICATED = "UNAUTHENTICATED"
    """The receiver does not accept commands from this `sender`."""

    FORBIDDEN = "FORBIDDEN"
    """Authenticated, but the sender's role does not grant this command (an observer's
    abort): docs/security.md."""

    REPLAYED = "REPLAYED"
    """This command id was seen before; the command is not executed again. The reply
    carries what is known of the first execution (for the arm: its latest feedback)."""

    BUSY = "BUSY"
    """The receiver cannot take this command now (the arm is executing another one, the
    executive already has a goal); the sender may retry later with a new id."""

    INFEASIBLE = "INFEASIBLE"
    """Understood but cannot be done in the current state: no plan exists, a precondition
    of the operator does not hold."""

    EXECUTION_ERROR = "EXECUTION_ERROR"
    """Started but failed while running (a jammed lock, a face that could not be grasped)."""

    TIMEOUT = "TIMEOUT"
    """The deadline passed before the command finished (or it arrived after its deadline)."""
