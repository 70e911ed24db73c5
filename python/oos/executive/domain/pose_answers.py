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


class LazyPoses(Sequence[ServicerPose]):
    """The model's ranked candidates (rows relative to `origin`), turned into ServicerPose
    only when looked at: the heuristics read a few of the first, of sets that can hold
    thousands."""

    def __init__(self, answer: PoseAnswer, origin: Cell) -> None:
        self._answer = answer
        self._origin = origin
        self._made: dict[int, ServicerPose] = {}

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
