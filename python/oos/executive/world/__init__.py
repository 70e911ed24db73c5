"""World state of the client satellite (docs/domain.md, paper section 6.2).

Re-exports the grid geometry, the servicer pose, the mutable `WorldState` with its undo log,
and the invariant checker.
"""

from oos.executive.world.geometry import (
    FACE_NAMES,
    FACE_VECTORS,
    ROTATION_COUNT,
    Cell,
    Face,
    face_index,
    local_face_of,
    neighbour,
    opposite,
    rot_from_rpy,
    rpy_of,
    world_face,
)
from oos.executive.world.invariants import check_invariants
from oos.executive.world.ports import INTERFACE, SERVICER, WORKER_TOOL, ModuleSpec, Port
from oos.executive.world.pose import POSE_ORIENTATIONS, ServicerPose
from oos.executive.world.state import WorldState

__all__ = [
    "FACE_NAMES",
    "FACE_VECTORS",
    "INTERFACE",
    "POSE_ORIENTATIONS",
    "ROTATION_COUNT",
    "SERVICER",
    "WORKER_TOOL",
    "Cell",
    "Face",
    "ModuleSpec",
    "Port",
    "ServicerPose",
    "WorldState",
    "check_invariants",
    "face_index",
    "local_face_of",
    "neighbour",
    "opposite",
    "rot_from_rpy",
    "rpy_of",
    "world_face",
]
