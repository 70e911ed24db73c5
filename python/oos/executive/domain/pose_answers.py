"""Answers to workspace-model pose queries, asked of the model only as far as needed.

A plan asks "which poses reach these targets?" of sets that can hold thousands of poses,
then mostly asks only whether there is one, or reads the first few: `PoseAnswer` asks the
model the cheap question first, and `LazyPoses` makes a `ServicerPose` only of a row read.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import overload

import numpy as np
from numpy.typing import NDArray

from oos import kin_core
from oos.executive.domain.kinematics import Target
from oos.executive.domain.model_tables import OFFSETS
from oos.executive.world.geometry import Cell
from oos.executive.world.pose import ServicerPose

_NO_ROWS: NDArray[np.int32] = np.zeros((0, 5), dtype=np.int32)


class PoseAnswer:
    """One workspace query (targets relative to the first one's cell), asked of the model
    only as far as needed: whether any pose reaches them all (cheap), or the ranked rows."""

    def __init__(
        self, model: kin_core.WorkspaceModel, rel: tuple[Target, ...], empty: bool
    ) -> None:
        self._model = model
        self._rel = rel
        self._rows: NDArray[np.int32] | None = _NO_ROWS if empty else None
        self._any: bool | None = False if empty else None
        self._bounds: tuple[Cell, Cell] | None = None

    def any(self) -> bool:
        if self._any is None:
            if self._rows is not None:
                self._any = len(self._rows) > 0
            else:
                self._any = self._model.any_pose_reaches_all(list(self._rel))
        return self._any

    def rows(self) -> NDArray[np.int32]:
        if self._rows is None:
            self._rows = (
                _NO_ROWS
                if self._any is False
                else self._model.poses_reaching_all(list(self._rel))[0]
            )
        return self._rows

    def bounds(self) -> tuple[Cell, Cell] | None:
        """The lowest and the highest base cell of the rows on each axis (relative to the
        first target's cell), or None if there are none: the box a batch over them reads."""
        if self._bounds is None:
            rows = self.rows()
            if len(rows) == 0:
                return None
            lo, hi = rows[:, :3].min(axis=0).tolist(), rows[:, :3].max(axis=0).tolist()
            self._bounds = ((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2]))
        return self._bounds


class LazyPoses(Sequence[ServicerPose]):
    """The model's ranked candidates (rows relative to `origin`), turned into ServicerPose
    only when looked at: the heuristics read a few of the first, of sets that can hold
    thousands."""

    def __init__(self, answer: PoseAnswer, origin: Cell) -> None:
        self._answer = answer
        self._origin = origin
        self._made: dict[int, ServicerPose] = {}

    @property
    def origin(self) -> Cell:
        """The cell the rows are relative to."""
        return self._origin

    def rows(self) -> NDArray[np.int32]:
        """The model's rows (x, y, z, offset, orientation), base cells relative to `origin`,
        best rated first (shared: not to be changed)."""
        return self._answer.rows()

    def bounds(self) -> tuple[Cell, Cell] | None:
        """The lowest and the highest base cell of the poses on each axis, or None if there
        are none."""
        got = self._answer.bounds()
        if got is None:
            return None
        (lx, ly, lz), (hx, hy, hz) = got
        x, y, z = self._origin
        return (lx + x, ly + y, lz + z), (hx + x, hy + y, hz + z)

    def pose(self, i: int) -> ServicerPose:
        """Pose `i` (0 <= i < len(self)), made once: `self[i]` without the checks."""
        return self._at(self._answer.rows(), i)

    def __bool__(self) -> bool:
        return self._answer.any()

    def __len__(self) -> int:
        return len(self._answer.rows())

    @overload
    def __getitem__(self, i: int) -> ServicerPose: ...

    @overload
    def __getitem__(self, i: slice) -> list[ServicerPose]: ...

    def __getitem__(self, i: int | slice) -> ServicerPose | list[ServicerPose]:
        rows = self._answer.rows()
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(rows)))]
        if i < 0:
            i += len(rows)
        if not 0 <= i < len(rows):
            raise IndexError(i)
        return self._at(rows, i)

    def __iter__(self) -> Iterator[ServicerPose]:
        rows = self._answer.rows()
        for i in range(len(rows)):
            yield self._at(rows, i)

    def _at(self, rows: NDArray[np.int32], i: int) -> ServicerPose:
        """Row i (in range) as a pose, made once."""
        made = self._made.get(i)
        if made is None:
            x, y, z, o, n = rows[i].tolist()
            c = self._origin
            made = self._made[i] = ServicerPose.trusted(
                (x + c[0], y + c[1], z + c[2]), OFFSETS[o], n
            )
        return made
