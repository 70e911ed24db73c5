"""The plan: the operator steps of docs/domain.md, in the JSON of docs/domain.md#files.

A `Step` is one operator with its arguments, told apart by `op`. The same `Step` values go
in a `Plan` (published on `tm/plan`, printed by `oos plan --json`) and, one at a time, in an
`ArmCommand`, so what the ground sees planned is literally what the arm is told to do.

Since `oos.plan/2` the steps that move the arm carry its `path`: the joint configurations
from where the arm is before the step to where the step leaves it, both included (empty:
the arm stays). `position_servicer` stows the arm along its path, then moves the servicer
body straight to the pose, or by way of the base positions `via`. An `oos.plan/1` document
(no paths) still decodes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, ClassVar

import msgspec

from oos.msgs import validate as v
from oos.msgs.base import Cell, Count, Face, FaceRef, Id, Joints, Message, Orientation, Part
from oos.msgs.world import ServicerPose

Path = Annotated[
    tuple[Joints, ...],
    msgspec.Meta(
        description="Joint configurations (radians) the arm moves through, in order, from "
        "its joints before the step to those after (both included); empty: it stays."
    ),
]
Via = Annotated[
    tuple[tuple[float, ...], ...],
    msgspec.Meta(
        description="Base positions (metres, client frame) the servicer body passes on its "
        "way to the pose, each [x, y, z]; empty: the straight move."
    ),
]

__all__ = [
    "Lock",
    "Pick",
    "Place",
    "Plan",
    "PlannerStats",
    "PositionServicer",
    "Step",
    "Unlock",
    "describe_step",
]


class PositionServicer(Part, frozen=True, kw_only=True, tag_field="op", tag="position_servicer"):
    """Stow the arm along `path`, then move the servicer (the worker arm's base) to `pose`,
    straight or by way of `via`."""

    pose: ServicerPose
    path: Path = ()
    via: Via = ()

    def __post_init__(self) -> None:
        _check_path(self.path)
        for i, p in enumerate(self.via):
            v.check_finite(f"via[{i}]", p)
            if len(p) != 3:
                raise v.FieldError(f"via[{i}]", f"expected [x, y, z], got {len(p)} numbers")


class Pick(Part, frozen=True, kw_only=True, tag_field="op", tag="pick"):
    """Grasp `module` by `face` with `arm`; closes the gripper lock. `joints` is the IK
    solution the planner checked (empty if the arm is to solve IK itself)."""

    arm: Id
    module: Id
    face: Face
    joints: Joints = ()
    path: Path = ()

    def __post_init__(self) -> None:
        v.check_id("arm", self.arm)
        v.check_id("module", self.module)
        v.check_face("face", self.face)
        v.check_finite("joints", self.joints)
        _check_path(self.path)


class Place(Part, frozen=True, kw_only=True, tag_field="op", tag="place"):
    """Put the module `arm` holds at `cell` with `orientation` (degrees)."""

    arm: Id
    module: Id
    cell: Cell
    orientation: Orientation
    joints: Joints = ()
    path: Path = ()

    def __post_init__(self) -> None:
        v.check_id("arm", self.arm)
        v.check_id("module", self.module)
        v.check_cell("cell", self.cell)
        v.check_orientation("orientation", self.orientation)
        v.check_finite("joints", self.joints)
        _check_path(self.path)


def _check_path(path: tuple[tuple[float, ...], ...]) -> None:
    """Every configuration finite and of one length."""
    for i, q in enumerate(path):
        v.check_finite(f"path[{i}]", q)
        if len(q) != len(path[0]):
            raise v.FieldError(f"path[{i}]", f"has {len(q)} joints, path[0] has {len(path[0])}")


class Lock(Part, frozen=True, kw_only=True, tag_field="op", tag="lock"):
    """Close the lock between faces `a` and `b` (either may be `["worker", "tool"]`)."""

    a: FaceRef
    b: FaceRef

    def __post_init__(self) -> None:
        v.check_lock("a", (self.a, self.b))


class Unlock(Part, frozen=True, kw_only=True, tag_field="op", tag="unlock"):
    """Open the lock between `a` and `b`; unlocking `["worker", "tool"]` opens the gripper."""

    a: FaceRef
    b: FaceRef

    def __post_init__(self) -> None:
        v.check_lock("a", (self.a, self.b))


Step = PositionServicer | Pick | Place | Lock | Unlock
"""One operator application; `op` on the wire says which."""


def describe_step(step: Step | Mapping[str, Any], op_width: int = 0) -> str:
    """A step as a person reads it, from a `Step` or its JSON form (docs/domain.md#files):
    `pick worker M9 by face +y`, `place worker M9 at [-1, 0, 0] orientation [0, 0, 0]`,
    `unlock M9 -x / M8 +x`, `position_servicer cell [0, -2, 0] offset [0, 0, 0]
    orientation 0`. The op name is padded to `op_width` (for a column of steps).

    >>> describe_step(Pick(arm="worker", module="M9", face="+y", joints=(0.1,)))
    'pick worker M9 by face +y'
    >>> describe_step({"op": "lock", "a": ["M9", "-x"], "b": ["M8", "+x"]}, op_width=8)
    'lock     M9 -x / M8 +x'
    """
    s: Mapping[str, Any] = step if isinstance(step, Mapping) else msgspec.to_builtins(step)
    op = s["op"]
    if op == "position_servicer":
        p = s["pose"]
        what = (
            f"cell {list(p['cell'])} offset {list(p.get('offset', (0, 0, 0)))} "
            f"orientation {p.get('orientation', 0)}"
        )
    elif op == "pick":
        what = f"{s['arm']} {s['module']} by face {s['face']}"
    elif op == "place":
        what = f"{s['arm']} {s['module']} at {list(s['cell'])} orientation {list(s['orientation'])}"
    else:
        what = f"{s['a'][0]} {s['a'][1]} / {s['b'][0]} {s['b'][1]}"
    return f"{op:<{op_width}} {what}"


class PlannerStats(Part, frozen=True, kw_only=True):
    """How hard the planner worked: wall time and method/operator expansions of the task
    plan, and the wall time of its arm motions."""

    time_ms: float
    expansions: Count
    motion_ms: float = 0.0

    def __post_init__(self) -> None:
        v.check_finite("time_ms", (self.time_ms, self.motion_ms))
        v.check_non_negative("time_ms", self.time_ms)
        v.check_non_negative("motion_ms", self.motion_ms)
        v.check_non_negative("expansions", self.expansions)


class Plan(Message, frozen=True, kw_only=True):
    """A complete plan, `tm/plan` payload and `oos plan --json` output (docs/domain.md#files).
    `oos.plan/1` (steps without paths) is read too, and keeps its schema.

    `goal_id` and `seq` are null when the plan did not come from a running executive (the
    CLI); on `tm/plan` they name the goal and order the plan among the other telemetry.
    """

    SCHEMA: ClassVar[str] = "oos.plan/2"
    schema: str = "oos.plan/2"
    scenario: str = ""
    goal_id: Id | None = None
    seq: Count | None = None
    planner: PlannerStats
    steps: tuple[Step, ...]

    def __post_init__(self) -> None:
        if self.schema != "oos.plan/1":  # the plan of before paths: a subset of this one
            v.check_schema("schema", self.schema, self.SCHEMA)
        self._check()

    def _check(self) -> None:
        v.check_optional_id("goal_id", self.goal_id)
        if self.seq is not None:
            v.check_non_negative("seq", self.seq)
