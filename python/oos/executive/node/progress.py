"""What the executive persists about its goal and its side of the arm link (one state-file
row, `store`), as typed structs: a row decodes field by field with defaults, so adding a
field with a default needs no migration; removing or changing one bumps the store's
schema version.

Link presence is not here: after a restart it is observed again (liveliness history).
"""

from __future__ import annotations

from typing import Any

import msgspec

from oos.executive.node.machine import Mode, Wait

__all__ = ["ArmSide", "Command", "Progress", "Saved"]


class Command(msgspec.Struct, kw_only=True):
    """The arm command whose outcome is not known yet; at most one exists.

    `deadline` and `reply_by` are on the executive's clock; `arm_deadline` is what the
    `ArmCommand` carries (the same deadline plus the clock tolerance).
    """

    id: str
    index: int
    step: dict[str, Any]
    arm_deadline: float
    deadline: float
    reply_by: float
    acked: bool = False
    sends: int = 1
    overruns: int = 0

    def timer(self) -> float:
        """When the executive must act on it if nothing is heard: resend or read."""
        return self.deadline if self.acked else min(self.reply_by, self.deadline)


class Progress(msgspec.Struct, kw_only=True):
    """The current (or last) goal."""

    goal_id: str | None = None
    goals: list[dict[str, Any]] = msgspec.field(default_factory=list)
    plan: list[dict[str, Any]] = msgspec.field(default_factory=list)
    index: int = 0
    replans: int = 0
    mode: Mode = Mode.IDLE
    detail: str = ""
    attempts: int = 0
    """Unsuccessful attempts in a row (refused or failed commands); a success resets it."""
    replan: bool = False
    """The plan must be made again from the model before the next dispatch."""
    report: bool = False
    """After an abort: say what the arm holds once the arm has been read."""


class ArmSide(msgspec.Struct, kw_only=True):
    """What the executive waits for from the arm, and what it knows of the arm's commands."""

    wait: Wait = Wait.NONE
    timer: float | None = None
    """Deadline of a READ, BACKOFF or STOP wait (a COMMAND wait uses its command's)."""
    pending: Command | None = None
    read_id: str | None = None
    read_failures: int = 0
    error: str = ""
    """Why the last state read failed."""
    stop_id: str | None = None
    stops: int = 0
    stale: bool = False
    """The model may differ from the arm's truth: read the arm before planning."""
    stray: str | None = None
    """A command of ours the arm may still run that is no longer tracked as in flight."""
    recent: list[str] = msgspec.field(default_factory=list)
    """The last command ids sent (to tell our late feedback from unknown ids)."""


class Saved(msgspec.Struct, kw_only=True):
    """One state-file row besides the world model and the faults."""

    progress: Progress
    arm: ArmSide
    seq: int
    arm_ids: int
    """Ids handed out for arm commands and stops (`<goal>/<n>`): never reused."""
    reads: int = 0
