"""The names the wire contract fixes, written once for every layer of oos.

A module's six faces are named `+x -x +y -y +z -z`, in this order: a face's index is also
its world direction's index (docs/domain.md). The servicer has one arm, `worker`; its
gripper is the port `[WORKER_ARM, GRIPPER_FACE]`. The kinematics core, the executive and
the simulated arm all take these from here. No imports: anything may import this.
"""

from __future__ import annotations

FACES = ("+x", "-x", "+y", "-y", "+z", "-z")
"""The six local faces of a module, in face-index order."""

WORKER_ARM = "worker"
"""The id of the servicer's arm: in plan steps, in the gripper's port and in key names."""

GRIPPER_FACE = "tool"
"""The face name of the arm's gripper interface: the port `["worker", "tool"]`."""

ARM_NODE = f"arm-{WORKER_ARM}"
"""The arm's liveliness node name (`<ns>/alive/arm-worker`) and its key in `Status.links`."""

GROUND_NODE = "ground"
"""A ground station's liveliness node name and its key in `Status.links`."""
