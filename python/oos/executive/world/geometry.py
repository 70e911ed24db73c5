"""Grid geometry: cells, the six face directions and the 24 grid rotations.

docs/domain.md: a module's orientation is `[roll, pitch, yaw]` in degrees, multiples of
90, meaning R = Rz(yaw) Ry(pitch) Rx(roll). Internally an orientation is an index 0..23 into
`ROTATIONS` (integer matrices), so comparing and hashing orientations is exact and cheap.

A `Face` is a direction index 0..5 in the order `+x -x +y -y +z -z` (`FACE_NAMES`); the
opposite of face f is `f ^ 1`. The same indices name local faces of a module and world
directions; `world_face(rot, local)` maps one to the other.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from itertools import product
from typing import Final

from oos.msgs.names import FACES

Cell = tuple[int, int, int]
Face = int
Matrix = tuple[tuple[int, int, int], tuple[int, int, int], tuple[int, int, int]]

FACE_NAMES: Final = FACES
FACE_VECTORS: Final[tuple[Cell, ...]] = (
    (1, 0, 0),
    (-1, 0, 0),
    (0, 1, 0),
    (0, -1, 0),
    (0, 0, 1),
    (0, 0, -1),
)
_FACE_OF_VECTOR: Final = {v: i for i, v in enumerate(FACE_VECTORS)}


def face_index(name: str) -> Face:
    """Index of a face name such as "+x"; raises ValueError for anything else."""
    try:
        return FACE_NAMES.index(name)
    except ValueError:
        raise ValueError(
            f"unknown face {name!r}, expected one of {', '.join(FACE_NAMES)}"
        ) from None


def as_cell(v: Sequence[int]) -> Cell:
    """A cell from any three-int sequence (the wire's tuples, YAML lists)."""
    if len(v) != 3:
        raise ValueError(f"a cell has three integers, got {list(v)}")
    return (int(v[0]), int(v[1]), int(v[2]))


def opposite(face: Face) -> Face:
    """The direction opposite to `face` (+x <-> -x, ...)."""
    return face ^ 1


def neighbour(cell: Cell, face: Face) -> Cell:
    """The cell next to `cell` in world direction `face`."""
    d = FACE_VECTORS[face]
    return (cell[0] + d[0], cell[1] + d[1], cell[2] + d[2])


Ring = tuple[Cell, Cell, Cell, Cell, Cell, Cell]
_RINGS_KEPT = 1 << 16


class _Rings(dict[Cell, Ring]):
    """The rings asked for so far, made on first use; emptied past `_RINGS_KEPT` cells."""

    def __missing__(self, cell: Cell) -> Ring:
        if len(self) >= _RINGS_KEPT:
            self.clear()
        x, y, z = cell
        got = self[cell] = (
            (x + 1, y, z), (x - 1, y, z), (x, y + 1, z), (x, y - 1, z), (x, y, z + 1), (x, y, z - 1)
        )  # fmt: skip
        return got


_RINGS = _Rings()
ring: Callable[[Cell], Ring] = _RINGS.__getitem__
"""`ring(cell)`: the six neighbour cells of `cell`, in face order (`ring(c)[f] ==
neighbour(c, f)`). Kept per cell: the planner asks about the same few cells thousands of
times per plan. (This and the table lookups below are the tables' own `__getitem__`: a
call costs no Python frame, and a plan makes about a thousand of them.)"""


def _matmul(a: Matrix, b: Matrix) -> Matrix:
    rows = [tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3)]
    return (rows[0], rows[1], rows[2])  # type: ignore[return-value]


_COS: Final = {0: 1, 90: 0, 180: -1, 270: 0}
_SIN: Final = {0: 0, 90: 1, 180: 0, 270: -1}


def _rx(d: int) -> Matrix:
    c, s = _COS[d], _SIN[d]
    return ((1, 0, 0), (0, c, -s), (0, s, c))


def _ry(d: int) -> Matrix:
    c, s = _COS[d], _SIN[d]
    return ((c, 0, s), (0, 1, 0), (-s, 0, c))


def _rz(d: int) -> Matrix:
    c, s = _COS[d], _SIN[d]
    return ((c, -s, 0), (s, c, 0), (0, 0, 1))


def _matrix_of_rpy(roll: int, pitch: int, yaw: int) -> Matrix:
    return _matmul(_rz(yaw % 360), _matmul(_ry(pitch % 360), _rx(roll % 360)))


def _build() -> tuple[tuple[Matrix, ...], tuple[tuple[int, int, int], ...]]:
    """Enumerate the 24 rotations in a fixed order; the first rpy reaching one is canonical."""
    mats: list[Matrix] = []
    rpys: list[tuple[int, int, int]] = []
    for yaw, pitch, roll in product((0, 90, 180, 270), repeat=3):
        m = _matrix_of_rpy(roll, pitch, yaw)
        if m not in mats:
            mats.append(m)
            rpys.append((roll, pitch, yaw))
    return tuple(mats), tuple(rpys)


ROTATIONS, _CANONICAL_RPY = _build()
ROTATION_COUNT: Final = len(ROTATIONS)
_INDEX_OF_MATRIX: Final = {m: i for i, m in enumerate(ROTATIONS)}


def _apply(m: Matrix, v: Cell) -> Cell:
    return (
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    )


# WORLD_FACE[rot][local] = world direction of local face; LOCAL_FACE is its inverse.
_WORLD_FACE: Final = tuple(
    tuple(_FACE_OF_VECTOR[_apply(m, FACE_VECTORS[f])] for f in range(6)) for m in ROTATIONS
)
_LOCAL_FACE: Final = tuple(tuple(row.index(w) for w in range(6)) for row in _WORLD_FACE)


def rot_from_rpy(rpy: tuple[int, int, int] | list[int]) -> int:
    """Rotation index of `[roll, pitch, yaw]` degrees; ValueError unless multiples of 90."""
    if len(rpy) != 3:
        raise ValueError(f"orientation needs 3 angles [roll, pitch, yaw], got {len(rpy)}")
    for a in rpy:
        if isinstance(a, bool) or not isinstance(a, int) or a % 90 != 0:
            raise ValueError(f"orientation angles must be integer multiples of 90, got {a!r}")
    return _INDEX_OF_MATRIX[_matrix_of_rpy(rpy[0], rpy[1], rpy[2])]


rpy_of: Callable[[int], tuple[int, int, int]] = _CANONICAL_RPY.__getitem__
"""`rpy_of(rot)`: canonical `[roll, pitch, yaw]` degrees (each in 0..270) of rotation
index `rot`."""


def world_face(rot: int, local: Face) -> Face:
    """World direction of local face `local` of a module with rotation `rot` (R f)."""
    return _WORLD_FACE[rot][local]


world_faces: Callable[[int], tuple[Face, ...]] = _WORLD_FACE.__getitem__
"""`world_faces(rot)`: `world_face(rot, f)` for f = 0..5, as one tuple (for loops over all
six faces)."""

local_faces: Callable[[int], tuple[Face, ...]] = _LOCAL_FACE.__getitem__
"""`local_faces(rot)`: `local_face_of(rot, w)` for w = 0..5, as one tuple."""


def local_face_of(rot: int, world: Face) -> Face:
    """The local face of a module with rotation `rot` that points in direction `world`."""
    return _LOCAL_FACE[rot][world]


def payload_direction(rpy: Sequence[int], local_face: str) -> Cell:
    """World direction (unit cell vector) of local face `local_face` (e.g. "+z") of a module
    turned by `rpy` degrees: what a picture needs to draw a payload where it is."""
    return FACE_VECTORS[world_face(rot_from_rpy(list(rpy)), face_index(local_face))]
