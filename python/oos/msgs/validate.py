"""The range checks of the wire contract, in one place.

Every struct's `__post_init__` calls these, so a message is checked both when Python code
builds it and when `msgs.codec.decode` reads it from the wire. A failing check raises
`FieldError` naming the field; the codec turns it into `DecodeError(VALIDATION_ERROR)` with
the full JSON path (msgspec adds where the struct sits, we add the field name).

Type checks (is it an int, is the field known) are msgspec's job and give FORMAT_ERROR;
only what the type cannot say lives here.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from oos.msgs.names import FACES, GRIPPER_FACE

__all__ = [
    "FACES",
    "GRIPPER_FACE",
    "MAX_ID_LENGTH",
    "FieldError",
    "check_cell",
    "check_distinct",
    "check_face",
    "check_face_ref",
    "check_finite",
    "check_id",
    "check_lock",
    "check_non_negative",
    "check_offset",
    "check_optional_id",
    "check_orientation",
    "check_schema",
    "check_unit_interval",
]

MAX_ID_LENGTH = 128
"""Longest id (command, goal, module, arm, sender) accepted, to bound memory per message."""

_MAX_DEGREES = 360
MAX_CELL_INDEX = 4096
"""Largest grid index magnitude of a cell on the wire: a client of 4096 cubes in a row is
far beyond any servicer's reach, and a bound keeps a signed goal at [10^30, 0, 0] from
reaching the planner (it is refused VALIDATION_ERROR, naming the field)."""


class FieldError(ValueError):
    """A value is out of its allowed range. `field` is the field name inside its struct."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"`{field}` {message}")
        self.field = field


def check_schema(field: str, value: str, expected: str) -> None:
    """Reject any schema version but the one this code speaks (no silent misreading)."""
    if value != expected:
        raise FieldError(
            field, f"is an unknown schema version: expected {expected!r}, got {value!r}"
        )


def check_id(field: str, value: str) -> None:
    """Ids are compared for idempotency and printed in logs: non-empty, bounded, no blanks."""
    if not value or value != value.strip():
        raise FieldError(
            field, f"must be a non-empty string without surrounding blanks, got {value!r}"
        )
    if len(value) > MAX_ID_LENGTH:
        raise FieldError(field, f"must be at most {MAX_ID_LENGTH} characters, got {len(value)}")


def check_optional_id(field: str, value: str | None) -> None:
    """Like `check_id`, but `None` (absent) is allowed."""
    if value is not None:
        check_id(field, value)


def _check_ints(field: str, value: Sequence[int], n: int) -> None:
    if len(value) != n:
        raise FieldError(field, f"must have {n} integers, got {len(value)}: {list(value)}")


def check_cell(field: str, value: Sequence[int]) -> None:
    """A grid cell is exactly `[i, j, k]`, each within +-MAX_CELL_INDEX."""
    _check_ints(field, value, 3)
    if any(abs(i) > MAX_CELL_INDEX for i in value):
        raise FieldError(
            field,
            f"cell indices must be within -{MAX_CELL_INDEX}..{MAX_CELL_INDEX}, got {list(value)}",
        )


def check_orientation(field: str, value: Sequence[int]) -> None:
    """`[roll, pitch, yaw]` in degrees, each a multiple of 90 within -360..360."""
    _check_ints(field, value, 3)
    for angle in value:
        if angle % 90 != 0 or abs(angle) > _MAX_DEGREES:
            raise FieldError(
                field, f"angles must be multiples of 90 degrees in -360..360, got {list(value)}"
            )


def check_offset(field: str, value: Sequence[int]) -> None:
    """A servicer half-cell offset is 3 values, each 0 or 1."""
    _check_ints(field, value, 3)
    if any(v not in (0, 1) for v in value):
        raise FieldError(field, f"must be 3 values each 0 or 1, got {list(value)}")


def check_face(field: str, value: str) -> None:
    """One of a module's six local faces (the gripper's `tool` is not a module face)."""
    if value not in FACES:
        raise FieldError(field, f"must be one of {', '.join(FACES)}, got {value!r}")


def check_face_ref(field: str, value: Sequence[str]) -> None:
    """`[module, face]` with a module face, or `[arm, "tool"]` for a gripper."""
    if len(value) != 2:
        raise FieldError(field, f"must be [module, face], got {list(value)}")
    owner, face = value
    check_id(field, owner)
    if face not in FACES and face != GRIPPER_FACE:
        raise FieldError(field, f"face must be one of {', '.join(FACES)} or 'tool', got {face!r}")


def check_lock(field: str, value: Sequence[Sequence[str]]) -> None:
    """A lock joins two different face references, at most one of them a gripper."""
    if len(value) != 2:
        raise FieldError(
            field, f"must be a pair [[module, face], [module, face]], got {len(value)}"
        )
    a, b = value
    check_face_ref(field, a)
    check_face_ref(field, b)
    if a[0] == b[0]:
        raise FieldError(field, f"must join two different modules, got {a[0]!r} twice")
    if a[1] == GRIPPER_FACE and b[1] == GRIPPER_FACE:
        raise FieldError(field, "cannot join two grippers")


def check_finite(field: str, values: Iterable[float]) -> None:
    """Joint angles and times must be real numbers (JSON has no NaN, Python callers might)."""
    for v in values:
        if not math.isfinite(v):
            raise FieldError(field, f"must be finite numbers, got {v!r}")


def check_non_negative(field: str, value: float) -> None:
    """Counters, indices and times are never negative."""
    if not value >= 0:
        raise FieldError(field, f"must be >= 0, got {value!r}")


def check_unit_interval(field: str, value: float) -> None:
    """A progress fraction lies in 0..1."""
    if not 0.0 <= value <= 1.0:
        raise FieldError(field, f"must be within 0..1, got {value!r}")


def check_distinct(field: str, values: Iterable[object]) -> None:
    """A list (module ids, cells, goal modules) holds each value once."""
    seen: set[object] = set()
    for v in values:
        if v in seen:
            raise FieldError(field, f"contains {v!r} more than once")
        seen.add(v)
