"""The world as it crosses the wire: modules, locks, anchor, grasp, servicer pose, faults.

One `WorldSnapshot` shape serves both the executive's model (`tm/world`) and the arm's
ground truth (`arm/<arm>/state`), so a ground station can diff them and the executive can
reconcile its model with the arm's after a link loss (docs/domain.md#replanning) field by field.

Only what a single struct can check is checked here (lengths, ranges, unique ids); the
invariants of docs/domain.md (nothing floats, locks touch) are the validator's job.
"""

from __future__ import annotations

from typing import Annotated

import msgspec

from oos.msgs import validate as v
from oos.msgs.base import Cell, Count, FaceRef, Id, Joints, LockPair, Orientation, Part

__all__ = [
    "ArmState",
    "Fault",
    "JammedLock",
    "ModuleState",
    "MotionCollision",
    "ServicerPose",
    "UngraspableFace",
    "WorldSnapshot",
]

Offset = Annotated[
    tuple[Annotated[int, msgspec.Meta(extra_json_schema={"enum": [0, 1]})], ...],
    msgspec.Meta(
        description="Half-cell offset, each 0 or 1 (1 adds half a cell on that axis).",
        extra_json_schema={"minItems": 3, "maxItems": 3},
    ),
]

Payload = Annotated[
    dict[str, str],
    msgspec.Meta(
        description='Payload faces: local face -> payload kind, e.g. {"+z": "antenna"}.',
        extra_json_schema={"propertyNames": {"enum": list(v.FACES)}},
    ),
]


class ServicerPose(Part, frozen=True, kw_only=True):
    """Pose of the worker arm's base relative to the client grid (docs/domain.md).

    `orientation` is an index into the executive's table of base orientations; the wire
    only promises a non-negative integer, the table is documented with the planner.
    """

    cell: Cell
    offset: Offset = (0, 0, 0)
    orientation: Count = 0

    def __post_init__(self) -> None:
        v.check_cell("cell", self.cell)
        v.check_offset("offset", self.offset)
        v.check_non_negative("orientation", self.orientation)


class ModuleState(Part, frozen=True, kw_only=True):
    """One module where it is now. `payload` maps a local face to its payload kind."""

    id: Id
    cell: Cell
    orientation: Orientation = (0, 0, 0)
    payload: Payload = msgspec.field(default_factory=dict)

    def __post_init__(self) -> None:
        v.check_id("id", self.id)
        v.check_cell("cell", self.cell)
        v.check_orientation("orientation", self.orientation)
        for face, kind in self.payload.items():
            v.check_face("payload", face)
            v.check_id("payload", kind)


class JammedLock(Part, frozen=True, kw_only=True, tag_field="kind", tag="jammed_lock"):
    """A lock that failed to open or close; the planner must not use it again."""

    a: FaceRef
    b: FaceRef

    def __post_init__(self) -> None:
        v.check_lock("a", (self.a, self.b))


class UngraspableFace(Part, frozen=True, kw_only=True, tag_field="kind", tag="ungraspable_face"):
    """A module face the gripper failed to hold; the planner must grasp another face."""

    face: FaceRef

    def __post_init__(self) -> None:
        v.check_face_ref("face", self.face)


class MotionCollision(Part, frozen=True, kw_only=True, tag_field="kind", tag="motion_collision"):
    """The arm's motion for a step would collide, so the step was not carried out: `part` is
    what hits (`link e1`, `grasped module M4`, `servicer body`), `obstacle` what it hits (a
    module id, `servicer body`, `link a1`). It lasts only for that step (the world is
    unchanged); the executive replans from the arm's state."""

    part: str
    obstacle: str


Fault = JammedLock | UngraspableFace | MotionCollision
"""A fault, told apart on the wire by `kind`."""


class ArmState(Part, frozen=True, kw_only=True):
    """What the arm itself reports: its joint angles and the face its gripper holds."""

    joints: Joints = ()
    grasped: FaceRef | None = None

    def __post_init__(self) -> None:
        v.check_finite("joints", self.joints)
        if self.grasped is not None:
            v.check_face_ref("grasped", self.grasped)


class WorldSnapshot(Part, frozen=True, kw_only=True):
    """The client satellite and the servicer at one instant.

    `grasped` is the `[module, face]` the worker gripper holds (or null); `anchor` is the
    module the holding arm keeps fixed; `faults` are the jammed locks and ungraspable faces
    known so far, which outlive a replan.
    """

    modules: tuple[ModuleState, ...]
    locks: tuple[LockPair, ...] = ()
    anchor: Id | None = None
    grasped: FaceRef | None = None
    servicer: ServicerPose
    faults: tuple[Fault, ...] = ()

    def __post_init__(self) -> None:
        v.check_distinct("modules", (m.id for m in self.modules))
        v.check_distinct("modules", (m.cell for m in self.modules))
        for lock in self.locks:
            v.check_lock("locks", lock)
        v.check_optional_id("anchor", self.anchor)
        if self.grasped is not None:
            v.check_face_ref("grasped", self.grasped)
