"""kin_core: the kinematics core of oos (Orocos KDL, FCL, Eigen), with Python conveniences.

How to call it::

    arm = kin_core.load_arm(oos.data.packaged_arm("lwr4"))
    ik = kin_core.IkSolver(arm.model)
    result = ik.solve(arm.model.forward(q), seed=np.zeros(arm.model.dof))

An arm motion: `JointPathChecker.check` a joint path in a `CollisionScene` (built from a
`CellOccupancy` by `add_module_boxes`), or let `JointPathPlanner.plan` find one.

The compiled module `kin_core._core` is private; everything public is re-exported here.
"""

from oos.kin_core._core import (
    NO_TAG,
    POSE_KINDS,
    ArmDescription,
    ArmModel,
    BoxDescription,
    CellOccupancy,
    Collision,
    CollisionScene,
    GraspConfirmer,
    GraspedModule,
    IkOptions,
    IkResult,
    IkSolver,
    InputError,
    JointPathCheck,
    JointPathChecker,
    JointPathPlan,
    JointPathPlanner,
    JointPathPlannerOptions,
    PoseGrid,
    SegmentDescription,
    ToolDescription,
    WorkspaceBuildParameters,
    WorkspaceBuildStats,
    WorkspaceModel,
    WorkspaceModelBuilder,
    add_module_boxes,
    base_transform,
    check_reach_batch,
    face_target,
    motion_radius_cells,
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
    "Collision",
    "CollisionScene",
    "GraspConfirmer",
    "GraspedModule",
    "IkOptions",
    "IkResult",
    "IkSolver",
    "InputError",
    "JointPathCheck",
    "JointPathChecker",
    "JointPathPlan",
    "JointPathPlanner",
    "JointPathPlannerOptions",
    "PoseGrid",
    "SegmentDescription",
    "ToolDescription",
    "WorkspaceBuildParameters",
    "WorkspaceBuildStats",
    "WorkspaceModel",
    "WorkspaceModelBuilder",
    "add_module_boxes",
    "base_transform",
    "check_reach_batch",
    "face_target",
    "load_arm",
    "motion_radius_cells",
]
