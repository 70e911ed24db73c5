"""Base classes and field types shared by every message.

Why a base: every struct of the contract is frozen (a received message is a value, not a
mutable object shared between callbacks), rejects unknown fields (a typo in a ground
station must not be silently dropped), and is keyword-only (fields can be added in any
order without breaking callers). Top-level messages also carry `schema`, the version of
their wire format, checked on every construction and decode.

Field types are `tuple[int, ...]` and not fixed-length tuples on purpose: a cell of the
wrong length is then a VALIDATION_ERROR naming the field, not a generic type error. The
JSON Schema still states the length (`minItems`/`maxItems`) for readers.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

import msgspec

from oos.msgs import validate as v

__all__ = [
    "Cell",
    "Count",
    "Face",
    "FaceRef",
    "Id",
    "Joints",
    "LockPair",
    "Message",
    "Orientation",
    "Part",
    "Seconds",
]

_FACE_NAMES = [*v.FACES, v.GRIPPER_FACE]

_CellIndex = Annotated[
    int,
    msgspec.Meta(extra_json_schema={"minimum": -v.MAX_CELL_INDEX, "maximum": v.MAX_CELL_INDEX}),
]
Cell = Annotated[
    tuple[_CellIndex, ...],
    msgspec.Meta(
        description="Grid cell [i, j, k]; its centre is edge * [i, j, k].",
        extra_json_schema={"minItems": 3, "maxItems": 3},
    ),
]
_RightAngle = Annotated[
    int, msgspec.Meta(extra_json_schema={"multipleOf": 90, "minimum": -360, "maximum": 360})
]
Orientation = Annotated[
    tuple[_RightAngle, ...],
    msgspec.Meta(
        description="[roll, pitch, yaw] in degrees, each a multiple of 90; "
        "R = Rz(yaw) Ry(pitch) Rx(roll).",
        extra_json_schema={"minItems": 3, "maxItems": 3},
    ),
]
Face = Annotated[
    str,
    msgspec.Meta(
        description="A module's local face: +x -x +y -y +z -z.",
        extra_json_schema={"enum": list(v.FACES)},
    ),
]
FaceRef = Annotated[
    tuple[str, ...],
    msgspec.Meta(
        description='[module, face] with face one of +x -x +y -y +z -z; ["worker", "tool"] '
        "is the worker arm's gripper.",
        extra_json_schema={
            "minItems": 2,
            "maxItems": 2,
            "prefixItems": [{"type": "string", "minLength": 1}, {"enum": _FACE_NAMES}],
        },
    ),
]
LockPair = Annotated[
    tuple[FaceRef, ...],
    msgspec.Meta(
        description="A lock: two face references, [[module, face], [module, face]].",
        extra_json_schema={"minItems": 2, "maxItems": 2},
    ),
]
Id = Annotated[
    str,
    msgspec.Meta(
        description="Non-empty identifier without surrounding blanks.",
        extra_json_schema={"minLength": 1, "maxLength": v.MAX_ID_LENGTH},
    ),
]
Count = Annotated[
    int,
    msgspec.Meta(description="A count or index, >= 0.", extra_json_schema={"minimum": 0}),
]
Seconds = Annotated[
    float,
    msgspec.Meta(
        description="Time in seconds since the UNIX epoch (UTC).",
        extra_json_schema={"minimum": 0},
    ),
]
Joints = Annotated[
    tuple[float, ...],
    msgspec.Meta(description="Joint angles of the arm in radians, base to tip."),
]


class Part(msgspec.Struct, frozen=True, forbid_unknown_fields=True, kw_only=True):
    """A struct nested inside a message (a placement, a step, a pose). No schema field."""


class Message(Part, frozen=True, kw_only=True):
    """A top-level message: what one Zenoh payload holds. Subclasses set `SCHEMA` and give
    `schema` the same default, so `Goal(...)` needs no version but the wire always has one."""

    SCHEMA: ClassVar[str] = ""
    schema: str = ""

    def __post_init__(self) -> None:
        v.check_schema("schema", self.schema, self.SCHEMA)
        self._check()

    def _check(self) -> None:
        """Range checks of the subclass' own fields (override; the base has none)."""
