"""Telemetry: what the executive publishes for the ground on `<ns>/tm/*`.

Every telemetry message carries `seq`, one counter per executive run shared by all
`tm/*` keys and strictly increasing, and `time` (seconds since the UNIX epoch, UTC). While
the ground link is down the executive buffers telemetry and delivers it when contact
returns (docs/domain.md#replanning); a ground station sorts by `seq` to restore the order across
keys and sees a gap as lost telemetry. `tm/plan` carries a `Plan` (msgs.plan), which has
`seq` too.
"""

from __future__ import annotations

import re
from enum import StrEnum, unique
from typing import ClassVar

import msgspec

from oos.msgs import validate as v
from oos.msgs.base import Count, Id, Message, Seconds
from oos.msgs.plan import Step
from oos.msgs.world import WorldSnapshot

__all__ = ["Event", "EventKind", "ExecState", "LinkState", "Status", "WorldTelemetry"]


@unique
class ExecState(StrEnum):
    """What the executive is doing (docs/domain.md#replanning)."""

    IDLE = "idle"
    """No goal."""
    PLANNING = "planning"
    """Planning or replanning for the goal."""
    EXECUTING = "executing"
    """Dispatching plan steps to the arm."""
    WAITING_LINK = "waiting_link"
    """The arm link is down; plan kept, nothing dispatched until the arm is back."""
    HOLDING_SAFE = "holding_safe"
    """No plan exists from the current state; holding still. `Status.detail` says why."""
    PAUSED = "paused"
    """Stopped by a `Pause` telecommand; waits for `Resume`."""
    DONE = "done"
    """The goal is reached."""
    ABORTED = "aborted"
    """The goal was dropped by an `Abort` telecommand."""


@unique
class LinkState(StrEnum):
    """Whether a peer's liveliness token is present."""

    UP = "up"
    DOWN = "down"


@unique
class EventKind(StrEnum):
    """Well-known `Event.kind` words. The wire accepts any snake_case word so that a new
    kind does not break old ground stations; these are the ones the executive uses."""

    TC_ACCEPTED = "tc_accepted"
    TC_REJECTED = "tc_rejected"
    PLAN_READY = "plan_ready"
    NO_PLAN = "no_plan"
    STEP_STARTED = "step_started"
    STEP_SUCCEEDED = "step_succeeded"
    STEP_FAILED = "step_failed"
    REPLAN = "replan"
    LINK_LOST = "link_lost"
    LINK_RESTORED = "link_restored"
    WORLD_RECONCILED = "world_reconciled"
    GOAL_DONE = "goal_done"
    GOAL_ABORTED = "goal_aborted"
    RESUMED_AFTER_RESTART = "resumed_after_restart"


_KIND = re.compile(r"[a-z][a-z0-9_]{0,63}")


def _check_tm(seq: int, time: float) -> None:
    v.check_non_negative("seq", seq)
    v.check_finite("time", (time,))
    v.check_non_negative("time", time)


class Status(Message, frozen=True, kw_only=True):
    """The executive's state, published on every change and periodically.

    `step_index` is the number of plan steps completed (0-based index of `current_step`),
    `step_total` the plan's length; `replans` counts replans for this goal. `links` maps a
    node name (as in `<ns>/alive/<node>`: `ground`, an arm name) to its link state.
    `insecure` is true in every status of an executive run with `--insecure` (lab only): it
    accepts unsigned telecommands (docs/security.md).
    """

    SCHEMA: ClassVar[str] = "oos.tm.status/1"
    schema: str = "oos.tm.status/1"
    seq: Count
    time: Seconds
    state: ExecState
    goal_id: Id | None = None
    step_index: Count = 0
    step_total: Count = 0
    current_step: Step | None = None
    replans: Count = 0
    links: dict[str, LinkState] = msgspec.field(default_factory=dict)
    detail: str = ""
    insecure: bool = False

    def _check(self) -> None:
        _check_tm(self.seq, self.time)
        v.check_optional_id("goal_id", self.goal_id)
        v.check_non_negative("step_index", self.step_index)
        v.check_non_negative("replans", self.replans)
        if self.step_index > self.step_total:
            raise v.FieldError(
                "step_index", f"must be <= step_total {self.step_total}, got {self.step_index}"
            )
        for node in self.links:
            v.check_id("links", node)


class Event(Message, frozen=True, kw_only=True):
    """Something that happened once (a link lost, a step failed), for the ground's log."""

    SCHEMA: ClassVar[str] = "oos.tm.event/1"
    schema: str = "oos.tm.event/1"
    seq: Count
    time: Seconds
    kind: str
    message: str = ""
    goal_id: Id | None = None

    def _check(self) -> None:
        _check_tm(self.seq, self.time)
        if not _KIND.fullmatch(self.kind):
            raise v.FieldError("kind", f"must be a snake_case word, got {self.kind!r}")
        v.check_optional_id("goal_id", self.goal_id)


class WorldTelemetry(Message, frozen=True, kw_only=True):
    """The executive's world model (what it believes, not the arm's ground truth)."""

    SCHEMA: ClassVar[str] = "oos.tm.world/1"
    schema: str = "oos.tm.world/1"
    seq: Count
    time: Seconds
    world: WorldSnapshot

    def _check(self) -> None:
        _check_tm(self.seq, self.time)
