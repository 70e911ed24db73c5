"""Telecommands: what a ground station sends the executive on `<ns>/tc`.

A telecommand is one of `Goal`, `Pause`, `Resume`, `Abort`, told apart by `kind`. Each
carries a command `id`: the executive remembers the ids it has answered and replies
REPLAYED to a repeat instead of acting twice, so a ground station may resend freely after
a lost reply. `sender` names the operator or station, for authentication and the log.

The id of a `Goal` is also the goal's id in telemetry (`Status.goal_id`).
"""

from __future__ import annotations

from typing import Annotated, ClassVar

import msgspec

from oos.msgs import validate as v
from oos.msgs.base import Cell, Id, Message, Orientation, Part

__all__ = [
    "MAX_GOAL_ID_LENGTH",
    "MAX_PLACEMENTS",
    "TC_SCHEMA",
    "Abort",
    "Goal",
    "Pause",
    "Placement",
    "Resume",
    "Telecommand",
]

TC_SCHEMA = "oos.tc/1"

MAX_GOAL_ID_LENGTH = v.MAX_ID_LENGTH - 16
"""Longest goal id: the executive's arm command ids are `<goal id>/<n>` (and its stops
`<goal id>/stop-<n>`), which must stay within MAX_ID_LENGTH."""

MAX_PLACEMENTS = 256
"""Most placements in one goal (a bound on the work before the first check answers)."""


class Placement(Part, frozen=True, kw_only=True):
    """Where the final state must have `module`: at `cell`, turned by `orientation`."""

    module: Id
    cell: Cell
    orientation: Orientation = (0, 0, 0)

    def __post_init__(self) -> None:
        v.check_id("module", self.module)
        v.check_cell("cell", self.cell)
        v.check_orientation("orientation", self.orientation)


class _Telecommand(Message, frozen=True, kw_only=True):
    """Fields every telecommand has: the command id and who sent it."""

    SCHEMA: ClassVar[str] = TC_SCHEMA
    schema: str = TC_SCHEMA
    id: Id
    sender: Id | None = None

    def _check(self) -> None:
        v.check_id("id", self.id)
        v.check_optional_id("sender", self.sender)


class Goal(_Telecommand, frozen=True, kw_only=True, tag_field="kind", tag="goal"):
    """Reach a state with all `placements` at once (docs/domain.md#files). Their order is the
    order the planner takes them up, not a hard order. Replaces no running goal: BUSY.
    Its id is at most MAX_GOAL_ID_LENGTH characters."""

    placements: Annotated[
        tuple[Placement, ...],
        msgspec.Meta(extra_json_schema={"minItems": 1, "maxItems": MAX_PLACEMENTS}),
    ]

    def _check(self) -> None:
        super()._check()
        if len(self.id) > MAX_GOAL_ID_LENGTH:
            raise v.FieldError(
                "id",
                f"of a goal must be at most {MAX_GOAL_ID_LENGTH} characters (arm command ids "
                f"are <goal id>/<n>), got {len(self.id)}",
            )
        if not self.placements:
            raise v.FieldError("placements", "must name at least one placement")
        if len(self.placements) > MAX_PLACEMENTS:
            raise v.FieldError(
                "placements",
                f"must name at most {MAX_PLACEMENTS} placements, got {len(self.placements)}",
            )
        v.check_distinct("placements", (p.module for p in self.placements))
        v.check_distinct("placements", (p.cell for p in self.placements))


class Pause(_Telecommand, frozen=True, kw_only=True, tag_field="kind", tag="pause"):
    """Finish the running step, then dispatch nothing until `Resume`."""


class Resume(_Telecommand, frozen=True, kw_only=True, tag_field="kind", tag="resume"):
    """Continue a paused goal (replanning first if the world changed meanwhile)."""


class Abort(_Telecommand, frozen=True, kw_only=True, tag_field="kind", tag="abort"):
    """Drop the goal: finish or stop the running step safely, then stay idle (`aborted`)."""


Telecommand = Goal | Pause | Resume | Abort
"""What `<ns>/tc` accepts; `kind` on the wire says which."""
