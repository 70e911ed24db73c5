"""Telecommands: what a ground station sends the executive on `<ns>/tc`, and its queries.

A telecommand is one of `Goal`, `Pause`, `Resume`, `Abort`, told apart by `kind`. Each
carries a command `id`: the executive remembers the ids it has answered and replies
REPLAYED to a repeat instead of acting twice, so a ground station may resend freely after
a lost reply. `sender` names the operator or station, for the log.

`oos.tc/2` telecommands carry `auth` (`msgs.auth.Auth`): the signature the executive
checks, on the raw payload, before anything decodes or acts on it (docs/security.md). An
`oos.tc/1` telecommand has no `auth`; the executive refuses it UNAUTHENTICATED unless it
runs with `--insecure` (lab only). The two versions differ in `schema` and `auth` only, so
the structs read both; which one a receiver takes is its authentication's decision.

`Query` is what a ground station sends on `<ns>/exec/status` and `<ns>/exec/log`: the two
questions the executive answers on request, signed like a telecommand.

The id of a `Goal` is also the goal's id in telemetry (`Status.goal_id`).
"""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

import msgspec

from oos.msgs import validate as v
from oos.msgs.auth import Auth
from oos.msgs.base import Cell, Id, Message, Orientation, Part

__all__ = [
    "MAX_GOAL_ID_LENGTH",
    "MAX_PLACEMENTS",
    "QUERY_SCHEMA",
    "TC_SCHEMA",
    "TC_SCHEMA_UNSIGNED",
    "Abort",
    "Goal",
    "Pause",
    "Placement",
    "Query",
    "Resume",
    "Telecommand",
]

TC_SCHEMA = "oos.tc/2"
"""The telecommand version: signed (`auth`)."""
TC_SCHEMA_UNSIGNED = "oos.tc/1"
"""The unsigned version, without `auth`: accepted only by an executive run `--insecure`."""
QUERY_SCHEMA = "oos.query/1"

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
    """Fields every telecommand has: the command id, who sent it, and its signature."""

    SCHEMA: ClassVar[str] = TC_SCHEMA
    schema: str = TC_SCHEMA
    id: Id
    sender: Id | None = None
    auth: Auth | None = None

    def __post_init__(self) -> None:
        if self.schema != TC_SCHEMA_UNSIGNED:  # the one older version the structs also read
            v.check_schema("schema", self.schema, self.SCHEMA)
        elif self.auth is not None:
            raise v.FieldError("auth", f"is not part of {TC_SCHEMA_UNSIGNED}; sign {TC_SCHEMA}")
        self._check()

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


class Query(Message, frozen=True, kw_only=True):
    """A question to the executive: `status` on `<ns>/exec/status` (the current `Status`),
    `fetch-log` on `<ns>/exec/log` (the onboard recording so far). Changes nothing onboard
    but is signed like a telecommand: the observer role may ask, nobody else."""

    SCHEMA: ClassVar[str] = QUERY_SCHEMA
    schema: str = QUERY_SCHEMA
    kind: Literal["status", "fetch-log"]
    id: Id | None = None
    sender: Id | None = None
    auth: Auth | None = None

    def _check(self) -> None:
        v.check_optional_id("id", self.id)
        v.check_optional_id("sender", self.sender)
