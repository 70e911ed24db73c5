"""Servicer pose: where the worker arm's base sits relative to the client grid.

docs/domain.md and paper section 5: the base sits at a cell, plus a half-cell `offset`
in {0,1}^3, with one of a finite set of base orientations, defined in one place for C++ and
Python alike: docs/servicer_poses.md (and kin_core's servicer_pose.hpp):

    orientation n (0..7) = the arm base frame turned about the client x axis by n * 45 degrees
    (0: arm up +z, 2: along -y, 4: down, 6: along +y; odd n are the 45-degree turns).

The base position in metres is `edge * (cell + offset / 2)`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Final, NamedTuple

from oos.executive.world.geometry import Cell

POSE_ORIENTATIONS: Final = tuple(n * 45 for n in range(8))
"""Turn in degrees about the client x axis of each base orientation index."""


class _PoseFields(NamedTuple):
    cell: Cell
    offset: Cell = (0, 0, 0)
    orientation: int = 0


class ServicerPose(_PoseFields):
    """A servicer pose; an immutable, ordered tuple so poses key caches and sort
    deterministically (the planner hashes and compares them constantly: a tuple does that
    at C speed, a dataclass does not)."""

    __slots__ = ()

    def __new__(cls, cell: Cell, offset: Cell = (0, 0, 0), orientation: int = 0) -> ServicerPose:
        if any(o not in (0, 1) for o in offset):
            raise ValueError(f"servicer offset entries must be 0 or 1, got {list(offset)}")
        if not 0 <= orientation < len(POSE_ORIENTATIONS):
            raise ValueError(
                f"servicer orientation must be 0..{len(POSE_ORIENTATIONS) - 1}, got {orientation}"
            )
        return super().__new__(cls, tuple(cell), tuple(offset), orientation)  # type: ignore[arg-type]

    @classmethod
    def trusted(cls, cell: Cell, offset: Cell, orientation: int) -> ServicerPose:
        """A pose from values already known valid (kin_core's rows): no checks, no
        conversion, so `cell` and `offset` must already be tuples of three ints."""
        return tuple.__new__(cls, (cell, offset, orientation))

    @classmethod
    def _make(cls, iterable: Iterable[Any]) -> ServicerPose:  # type: ignore[override]
        """As the tuple's `_make`, but checked like the constructor."""
        return cls(*iterable)

    def _replace(self, **changes: Any) -> ServicerPose:
        """As the tuple's `_replace`, but checked like the constructor."""
        return type(self)(**{**self._asdict(), **changes})

    @classmethod
    def from_json(cls, p: dict[str, Any]) -> ServicerPose:
        """The inverse of `to_json` (offset optional, default 0 0 0); ValueError if invalid."""
        return cls(tuple(p["cell"]), tuple(p.get("offset", (0, 0, 0))), p["orientation"])

    def to_json(self) -> dict[str, object]:
        """The file/wire form `{"cell": [..], "offset": [..], "orientation": n}`."""
        return {
            "cell": list(self.cell),
            "offset": list(self.offset),
            "orientation": self.orientation,
        }

    def doubled(self) -> Cell:
        """Base position in half-cell units (2 * cell + offset): exact integer geometry."""
        return (
            2 * self.cell[0] + self.offset[0],
            2 * self.cell[1] + self.offset[1],
            2 * self.cell[2] + self.offset[2],
        )
