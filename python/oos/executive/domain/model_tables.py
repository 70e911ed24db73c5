"""Facts of one workspace model alone, read from it once and shared by every ArmKinematics.

They do not depend on the scene, so any number of adapters over the same model (one per
plan, per thread) share them: the reachable set, the pose queries answered so far, the
bounding box of the base cells reaching each face, and (with the arm's servicer body) the
cells the body occupies per pose kind. Each is kept per model (`lru_cache`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

from oos import kin_core
from oos.executive.domain.kinematics import Target
from oos.executive.world.geometry import Cell, Face
from oos.executive.world.pose import ServicerPose
from oos.kin_core.workspace import offset_vector

if TYPE_CHECKING:
    from oos.executive.domain.pose_answers import PoseAnswer

OFFSETS: tuple[Cell, ...] = tuple(offset_vector(o) for o in range(8))
"""The servicer's base offsets, in kin_core's order."""

_KIND_BASE = {v: 8 * o for o, v in enumerate(OFFSETS)}  # offset -> 8 * its index


def pose_kind(pose: ServicerPose) -> int:
    """The pose's kind as kin_core numbers it: 8 * offset index + orientation."""
    return _KIND_BASE[pose.offset] + pose.orientation


@lru_cache(maxsize=8)
def reachable_targets(model: kin_core.WorkspaceModel) -> frozenset[tuple[Cell, int, Cell, Face]]:
    """Every (pose offset, orientation, target cell relative to the pose's, face) the model
    reaches: a few thousand, read from the model once (about 7 ms for the LWR's) so that
    `reaches` is a set lookup. A fact of the model alone, shared by every ArmKinematics."""
    out = set()
    for kind in range(kin_core.POSE_KINDS):
        offset = OFFSETS[kind // 8]
        for d, face, _ in model.faces_reachable((0, 0, 0), kind // 8, kind % 8):
            out.add((offset, kind % 8, (d[0], d[1], d[2]), face))
    return frozenset(out)


ANSWERS_KEPT = 4096
"""Workspace queries kept per model (a plan asks about a hundred shapes; an answer holds at
most the poses reaching one face, some 25 kB): past it they start anew."""


@lru_cache(maxsize=8)
def model_answers(model: kin_core.WorkspaceModel) -> dict[tuple[Target, ...], PoseAnswer]:
    """The workspace queries asked of `model` so far, by target set relative to its first
    cell: facts of the model alone (they do not depend on the scene), so every
    ArmKinematics over the model shares them."""
    return {}


@lru_cache(maxsize=8)
def face_boxes(model: kin_core.WorkspaceModel) -> tuple[tuple[Cell, Cell], ...]:
    """Per face, the bounds of the base cells (relative to the module) of the poses reaching
    it: facts of the model alone, so shared by every ArmKinematics over it."""
    out = []
    for face in range(6):
        rows = model.poses_reaching_all([((0, 0, 0), face)])[0]
        if len(rows) == 0:
            out.append(((1, 1, 1), (0, 0, 0)))  # an empty box
            continue
        lo, hi = rows[:, :3].min(axis=0).tolist(), rows[:, :3].max(axis=0).tolist()
        out.append(((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])))
    return tuple(out)


@lru_cache(maxsize=8)
def body_offsets(
    arm: kin_core.ArmModel, model: kin_core.WorkspaceModel
) -> dict[int, frozenset[Cell]]:
    """Per pose kind asked so far, the cells (relative to the base cell) the servicer body
    occupies (`GraspConfirmer.body_cells`): facts of the arm and the model alone, so every
    ArmKinematics over them shares them (a fresh adapter per plan would read them again)."""
    return {}
