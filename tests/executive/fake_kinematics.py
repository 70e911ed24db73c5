"""FakeKinematics: a deterministic geometric STAND-IN for the real kinematics adapter.

It is not a robot model. It lets the planner's tests run without IK or FCL, on rules simple
enough to reason about by hand; the tests that matter for reachability run against the real
`ArmKinematics` as well.

Geometry, all in exact half-cell integer units (`2 * cell + offset`):
- a module face (cell c, world direction d) has its centre at `2c + d`;
- it is reachable from a base b if b lies strictly in front of the face (d . (b - centre)
  >= 1) and the squared distance is within [MIN_D2, MAX_D2] (about 1 to 3 cells);
- the servicer body fills every cell whose closed cube contains b;
- `confirm` also needs the cell in front of the face (where the gripper goes) to be free
  of modules other than `held`, and returns a fixed-length 7-tuple of "joint angles"
  computed from the offset vector;
- candidate poses are the cells within 3 of the target with offsets (0,0,0) or (1,1,1)
  and orientation 0, rated by closeness to a preferred distance, then pose order; at most
  MAX_POSES are returned.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import product

from oos.executive.world.geometry import FACE_VECTORS, Cell, Face, neighbour
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WorldState

MIN_D2 = 4
MAX_D2 = 36
PREFERRED_D2 = 14
MAX_POSES = 32
_OFFSETS: tuple[Cell, ...] = ((0, 0, 0), (1, 1, 1))


def _vec(pose: ServicerPose, cell: Cell, face: Face) -> tuple[int, int, int]:
    b = pose.doubled()
    d = FACE_VECTORS[face]
    return (b[0] - 2 * cell[0] - d[0], b[1] - 2 * cell[1] - d[1], b[2] - 2 * cell[2] - d[2])


def _reach_doubled(b: Cell, cell: Cell, face: Face) -> bool:
    d = FACE_VECTORS[face]
    v0, v1, v2 = b[0] - 2 * cell[0] - d[0], b[1] - 2 * cell[1] - d[1], b[2] - 2 * cell[2] - d[2]
    if d[0] * v0 + d[1] * v1 + d[2] * v2 < 1:
        return False
    return MIN_D2 <= v0 * v0 + v1 * v1 + v2 * v2 <= MAX_D2


def body_cells(pose: ServicerPose) -> list[Cell]:
    """Cells the fake servicer body fills: those whose closed cube holds the base point."""
    b = pose.doubled()
    axes = [[c for c in range((x - 1) // 2, (x + 1) // 2 + 1) if abs(x - 2 * c) <= 1] for x in b]
    return [(i, j, k) for i in axes[0] for j in axes[1] for k in axes[2]]


class FakeKinematics:
    """Stand-in `Kinematics` (see module doc); counts calls so tests can check caching."""

    def __init__(self) -> None:
        self.calls = {"poses_reaching": 0, "reaches": 0, "confirm": 0, "servicer_fits": 0}

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        self.calls["reaches"] += 1
        return self._reach(pose, cell, face)

    @staticmethod
    def _reach(pose: ServicerPose, cell: Cell, face: Face) -> bool:
        return _reach_doubled(pose.doubled(), cell, face)

    def poses_reaching(self, targets: Sequence[tuple[Cell, Face]]) -> list[ServicerPose]:
        self.calls["poses_reaching"] += 1
        if not targets:
            return []
        (c0, f0), rest = targets[0], targets[1:]
        out = []
        for (dx, dy, dz), off in _RELATIVE[f0]:
            cell = (c0[0] + dx, c0[1] + dy, c0[2] + dz)
            b = (2 * cell[0] + off[0], 2 * cell[1] + off[1], 2 * cell[2] + off[2])
            if all(_reach_doubled(b, c, f) for c, f in rest):
                out.append(ServicerPose(cell, off, 0))
                if len(out) == MAX_POSES:
                    break
        return out

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        self.calls["servicer_fits"] += 1
        return all(c not in state.occupant for c in body_cells(pose))

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        return cell in body_cells(pose)

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        self.calls["confirm"] += 1
        if not self._reach(pose, cell, face):
            return None
        if any(state.occupant.get(c, held) != held for c in body_cells(pose)):
            return None
        if state.occupant.get(neighbour(cell, face), held) != held:
            return None
        v = _vec(pose, cell, face)
        r = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        return (
            round(math.atan2(-v[1], -v[0]), 6),
            round(math.asin(max(-1.0, min(1.0, -v[2] / r))), 6),
            0.0,
            round(1.0 - r / 8.0, 6),
            0.0,
            round(face * math.pi / 6.0 - math.pi / 2.0, 6),
            0.0,
        )


def _relative_table() -> list[list[tuple[Cell, Cell]]]:
    """Per world face: (cell offset, half-cell offset) of every pose reaching a face of a
    module at the origin, best rated first (the fake's "inverse workspace model")."""
    table = []
    origin = (0, 0, 0)
    for face in range(6):
        rated = []
        for dx, dy, dz in product(range(-3, 4), repeat=3):
            for off in _OFFSETS:
                p = ServicerPose((dx, dy, dz), off, 0)
                if FakeKinematics._reach(p, origin, face):
                    v = _vec(p, origin, face)
                    rating = abs(v[0] ** 2 + v[1] ** 2 + v[2] ** 2 - PREFERRED_D2)
                    rated.append((rating, (dx, dy, dz), off))
        rated.sort()
        table.append([(c, off) for _, c, off in rated])
    return table


_RELATIVE = _relative_table()
