"""The arm link: commands (executive -> arm), feedback, and the ground-truth state query.

The executive sends one operator step per `ArmCommand` on `<ns>/arm/<arm>/cmd`; the arm
replies at once with an `Ack` (accepted = OK, else why not), then publishes `ArmFeedback`
on `<ns>/arm/<arm>/feedback` until a terminal status. A `StateRequest` on
`<ns>/arm/<arm>/state` returns a `StateReply`: what is really there, which the executive
reconciles its model with after a link loss (docs/domain.md#replanning).

The three requests (command, stop, state request) are signed: `auth` is the executive's
signature with its onboard SA, and the arm acts on none it cannot verify
(docs/security.md). The arm's replies, feedback and state are not signed: on a link with
mutual TLS and access control only the arm may send them.
"""

from __future__ import annotations

from enum import StrEnum, unique
from typing import Annotated, ClassVar

import msgspec

from oos.msgs import validate as v
from oos.msgs.auth import Auth
from oos.msgs.base import Id, Message, Seconds
from oos.msgs.codes import ReplyCode
from oos.msgs.plan import Step
from oos.msgs.world import ArmState, Fault, WorldSnapshot

__all__ = ["ArmCommand", "ArmFeedback", "ArmStop", "FeedbackStatus", "StateReply", "StateRequest"]

Fraction = Annotated[
    float,
    msgspec.Meta(
        description="Fraction done, 0..1.", extra_json_schema={"minimum": 0, "maximum": 1}
    ),
]


class ArmCommand(Message, frozen=True, kw_only=True):
    """Execute one operator `step` and report a terminal feedback by `deadline`.

    `deadline` is absolute time in seconds since the UNIX epoch (UTC) on the onboard clock
    the nodes share. An arm that cannot finish by then fails the command with TIMEOUT; one
    that receives it after the deadline rejects it with TIMEOUT. A repeated `id` is never
    executed twice: the arm replies REPLAYED with the latest feedback of the first run.
    """

    SCHEMA: ClassVar[str] = "oos.arm.cmd/2"
    schema: str = "oos.arm.cmd/2"
    id: Id
    deadline: Seconds
    step: Step
    auth: Auth | None = None

    def _check(self) -> None:
        v.check_id("id", self.id)
        v.check_finite("deadline", (self.deadline,))
        v.check_non_negative("deadline", self.deadline)


@unique
class FeedbackStatus(StrEnum):
    """Where a command is: still running, or finished one way or the other."""

    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class ArmFeedback(Message, frozen=True, kw_only=True):
    """Progress of command `id`. Exactly one feedback per command is terminal.

    `code` is OK while running and on success; on failure it says why (EXECUTION_ERROR,
    TIMEOUT, INFEASIBLE) and `fault`, when known, names the jammed lock or the face that
    could not be grasped, for the executive to mark in its world model and replan around.
    `time` is seconds since the UNIX epoch when the arm sent it.
    """

    SCHEMA: ClassVar[str] = "oos.arm.feedback/1"
    schema: str = "oos.arm.feedback/1"
    id: Id
    time: Seconds
    status: FeedbackStatus
    code: ReplyCode = ReplyCode.OK
    message: str = ""
    progress: Fraction = 0.0
    arm: ArmState
    fault: Fault | None = None

    def _check(self) -> None:
        v.check_id("id", self.id)
        v.check_finite("time", (self.time,))
        v.check_non_negative("time", self.time)
        v.check_unit_interval("progress", self.progress)
        failed = self.status == FeedbackStatus.FAILED
        if failed == (self.code == ReplyCode.OK):
            want = "an error code" if failed else "OK"
            raise v.FieldError(
                "code", f"must be {want} when status is {self.status}, got {self.code}"
            )
        if self.fault is not None and not failed:
            raise v.FieldError("fault", f"may be set only when status is failed, got {self.status}")

    @property
    def terminal(self) -> bool:
        """True when the command has finished (succeeded or failed)."""
        return self.status != FeedbackStatus.RUNNING


class ArmStop(Message, frozen=True, kw_only=True):
    """Stop command `command` (or whatever runs, when null) as soon as it is safe.

    Sent on `<ns>/arm/<arm>/stop`; the reply is an `Ack` with the stop's own `id`. The arm
    finishes the current motion segment to a standstill and does not apply the stopped
    step. The grasp is kept: opening the gripper could leave a module floating, and a
    module the gripper holds is fixed to the servicer. The stopped command then ends with a
    terminal FAILED feedback, code EXECUTION_ERROR, message "stopped". A stop when nothing
    runs, or for a command that has already ended, is OK and changes nothing (the reply
    says so), so a stop can be resent safely.
    """

    SCHEMA: ClassVar[str] = "oos.arm.stop/2"
    schema: str = "oos.arm.stop/2"
    id: Id
    command: Id | None = None
    auth: Auth | None = None

    def _check(self) -> None:
        v.check_id("id", self.id)
        v.check_optional_id("command", self.command)


class StateRequest(Message, frozen=True, kw_only=True):
    """Ask the arm for its ground truth. `id` is echoed in the reply, for logs and matching.

    An empty query payload means the same as a request without an id.
    """

    SCHEMA: ClassVar[str] = "oos.arm.state_request/2"
    schema: str = "oos.arm.state_request/2"
    id: Id | None = None
    auth: Auth | None = None

    def _check(self) -> None:
        v.check_optional_id("id", self.id)


class StateReply(Message, frozen=True, kw_only=True):
    """The arm's and the client's ground truth ("perception") at `time`.

    `busy` is the id of the command the arm is executing, or null when idle; the executive
    uses it after a link loss to tell a command still running from one never received.
    """

    SCHEMA: ClassVar[str] = "oos.arm.state/1"
    schema: str = "oos.arm.state/1"
    id: Id | None = None
    time: Seconds
    busy: Id | None = None
    arm: ArmState
    world: WorldSnapshot

    def _check(self) -> None:
        v.check_optional_id("id", self.id)
        v.check_finite("time", (self.time,))
        v.check_non_negative("time", self.time)
        v.check_optional_id("busy", self.busy)
        if self.arm.grasped != self.world.grasped:
            raise v.FieldError(
                "arm",
                f"grasped {self.arm.grasped} disagrees with world grasped {self.world.grasped}",
            )
