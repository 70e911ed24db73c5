"""kin_core: the kinematics core of oos (Orocos KDL, FCL, Eigen), with Python conveniences.

How to call it::

    arm = kin_core.load_arm(oos.data.packaged_arm("lwr4"))
    ik = kin_core.IkSolver(arm.model)
    result = ik.solve(arm.model.forward(q), seed=np.zeros(arm.model.dof))

The compiled module `kin_core._core` is private; everything public is re-exported here.
"""

from oos.kin_core._core import (
    NO_TAG,
    POSE_KINDS,
    ArmDescription,
    ArmModel,
    BoxDescription,
    CellOccupancy,
    CollisionScene,
    GraspConfirmer,
    IkOptions,
    IkResult,
    IkSolver,
    InputError,
    PoseGrid,
    SegmentDescription,
    ToolDescription,
    WorkspaceBuildParameters,
    WorkspaceBuildStats,
    WorkspaceModel,
    WorkspaceModelBuilder,
    base_transform,
    check_reach_batch,
    face_target,
)
from oos.kin_core.arm_file import ArmFile, ArmFileError, load_arm

__all__ = [
    "NO_TAG",
    "POSE_KINDS",
    "ArmDescription",
    "ArmFile",
    "ArmFileError",
    "ArmModel",
    "BoxDescription",
    "CellOccupancy",
    "CollisionScene",
    "GraspConfirmer",
    "IkOptions",
    "IkResult",
    "IkSolver",
    "InputError",
    "PoseGrid",
    "SegmentDescription",
    "ToolDescription",
    "WorkspaceBuildParameters",
    "WorkspaceBuildStats",
    "WorkspaceModel",
    "WorkspaceModelBuilder",
    "base_transform",
    "check_reach_batch",
    "face_target",
    "load_arm",
]
