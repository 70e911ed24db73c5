"""The grid, the faces and the 24 rotations, written for the oracle alone.

Rotations are numpy integer matrices built from `R = Rz(yaw) Ry(pitch) Rx(roll)`
(docs/domain.md, "Modules and orientations"); the executive uses a table of indices
instead. Two spellings of one orientation are the same matrix, so comparing them is exact.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from itertools import product

import numpy as np

from oos.msgs.names import FACES as FACE_NAMES
from oos.msgs.names import GRIPPER_FACE, WORKER_ARM

Vec = tuple[int, int, int]
"""A cell, or a unit direction of the grid."""

Port = tuple[str, str]
"""`(module, local face)`; the gripper is `TOOL`."""

FACES: dict[str, Vec] = {
    "+x": (1, 0, 0),
    "-x": (-1, 0, 0),
    "+y": (0, 1, 0),
    "-y": (0, -1, 0),
    "+z": (0, 0, 1),
    "-z": (0, 0, -1),
}
"""Local face name -> the direction it faces in the module's own frame (FACE_NAMES order)."""

DIRECTIONS: tuple[Vec, ...] = tuple(FACES[f] for f in FACE_NAMES)
TOOL: Port = (WORKER_ARM, GRIPPER_FACE)


def add(a: Vec, b: Vec) -> Vec:
    """`a + b`, cell plus direction."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def direction_name(d: Vec) -> str:
    """The name (`+x` ...) of a world direction."""
    return FACE_NAMES[DIRECTIONS.index(d)]


def neg(d: Vec) -> Vec:
    """The opposite direction."""
    return (-d[0], -d[1], -d[2])


def rotation(rpy: Sequence[int]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) as an integer matrix; ValueError unless three
    integer multiples of 90 degrees."""
    if len(rpy) != 3 or any(isinstance(a, bool) or not isinstance(a, int) or a % 90 for a in rpy):
        raise ValueError(f"orientation: expected [roll, pitch, yaw], multiples of 90, got {rpy!r}")
    return _matrix(int(rpy[0]) % 360, int(rpy[1]) % 360, int(rpy[2]) % 360).copy()


@lru_cache(maxsize=64)
def _matrix(roll: int, pitch: int, yaw: int) -> np.ndarray:
    r, p, y = (np.deg2rad(a) for a in (roll, pitch, yaw))
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    out: np.ndarray = np.rint(rz @ ry @ rx).astype(int)
    out.flags.writeable = False
    return out


def turn(rot: np.ndarray, d: Vec) -> Vec:
    """Direction `d` turned by `rot`."""
    v = rot @ np.array(d)
    return (int(v[0]), int(v[1]), int(v[2]))


def canonical_rpy(rot: np.ndarray) -> tuple[int, int, int]:
    """The one spelling of `rot` that output uses (docs/domain.md): the first
    `[roll, pitch, yaw]` giving it, angles counting 0, 90, 180, 270, yaw slowest."""
    for yaw, pitch, roll in product((0, 90, 180, 270), repeat=3):
        if np.array_equal(_matrix(roll, pitch, yaw), rot):
            return (roll, pitch, yaw)
    raise ValueError(f"not a rotation of the cube: {rot.tolist()}")


def cell_of(v: Sequence[int]) -> Vec:
    """A cell from its JSON list."""
    return (int(v[0]), int(v[1]), int(v[2]))
