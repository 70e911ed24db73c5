"""The five operators with the exact preconditions of docs/domain.md (paper 6.3).

Each operator checks every precondition before it changes anything, then applies its
effect through the `WorldState` mutators (so the engine can undo it). A refused operator
returns `Failure` with a sentence naming the precondition that blocked it.

Notes on reading the preconditions:
- "empty" means no module in the cell; for `place` the held module's old cell is empty.
- `position_servicer` checks the servicer body (`servicer_fits`). With the arm empty the arm
  is stowed; while it holds a module, arm and module ride along in their last confirmed
  configuration, and the next `place` re-confirms IK + collision at the target. The motions
  themselves are planned after the task plan (`domain.motion`).
- Invariant 1 is kept by `place` too: the target may not be in front of a payload, the held
  module's own payloads must face empty cells, and the target may not be one of the cells
  the servicer body occupies (the body fits before the place, as `position_servicer` and the
  planner's start check keep it, and the place only adds the target to the occupied cells).
"""

from __future__ import annotations

from oos.executive.domain.kinematics import Kinematics
from oos.executive.htn import Failure, Success
from oos.executive.world.geometry import FACE_NAMES, Cell, neighbour, rpy_of, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WORKER_TOOL, Neighbours, Port, WorldState
from oos.msgs.names import WORKER_ARM

APPLIED = Success()
"""What an operator without step data returns (immutable, so one serves every step)."""


class Operators:
    """The operators bound to one `Kinematics` (`methods.build_domain` declares them)."""

    def __init__(self, kin: Kinematics) -> None:
        self.kin = kin

    def position_servicer(self, state: WorldState, pose: ServicerPose) -> Success | Failure:
        """position_servicer(pose): the servicer body at `pose` overlaps no module."""
        if not self.kin.servicer_fits(state, pose):
            return Failure(f"position_servicer: servicer body at {pose.to_json()} hits a module")
        state.set_pose(pose)
        return APPLIED

    def pick(self, state: WorldState, arm: str, module: str, face: str) -> Success | Failure:
        """pick(arm, module, face): arm empty, not the anchor, interface with an empty front,
        three empty neighbours, reachable (workspace model, then IK + collision)."""
        what = f"pick({arm}, {module}, {face})"
        if arm != WORKER_ARM:
            return Failure(f"{what}: unknown arm {arm!r}")
        held = state.taken()
        if held is not None:
            return Failure(f"{what}: the arm already holds {held}")
        if module == state.anchor:
            return Failure(f"{what}: {module} is the anchor")
        local = FACE_NAMES.index(face)
        if not state.specs[module].is_interface(local):
            return Failure(f"{what}: face {face} is payload {state.specs[module].faces[local]!r}")
        cell = state.cell_of[module]
        w = state.world_dir(module, local)
        front = neighbour(cell, w)
        if front in state.occupant:
            return Failure(f"{what}: {state.occupant[front]} is in front of face {face}")
        free = state.empty_neighbours(cell)
        if free < 3:
            return Failure(f"{what}: {module} is not accessible ({free} empty neighbours, need 3)")
        joints = self._reach(state, cell, w, None)
        if isinstance(joints, Failure):
            return Failure(f"{what}: {joints.reason}")
        state.add_lock(WORKER_TOOL, (module, face))
        return Success((("joints", joints),))

    def place(
        self, state: WorldState, arm: str, module: str, cell: Cell, rot: int
    ) -> Success | Failure:
        """place(arm, cell, orientation) of the held `module`: no module locks left, target
        empty with three empty neighbours, gripper cell empty, payload rules, reachable, the
        target outside the servicer body."""

        def what() -> str:  # formatted only for a refusal: most places succeed
            return f"place({arm}, {module}, {list(cell)}, {list(rpy_of(rot))})"

        if arm != WORKER_ARM or state.taken() != module:
            return Failure(f"{what()}: the arm does not hold {module}")
        locks = state.module_locks(module)
        if locks:
            return Failure(f"{what()}: {module} is still locked to {locks[0][1][0]}")
        why = place_problem(state, module, cell, rot)
        if why is not None:
            return Failure(f"{what()}: {why}")
        grasped = state.grasped_face()
        assert grasped is not None
        w = world_face(rot, grasped)
        joints = self._reach(state, cell, w, module)
        if isinstance(joints, Failure):
            return Failure(f"{what()}: {joints.reason}")
        if self.kin.body_occupies(state.pose, cell):
            return Failure(f"{what()}: the module would overlap the servicer body")
        state.move_module(module, cell, rot)
        return Success((("joints", joints),))

    def lock(self, state: WorldState, a: Port, b: Port) -> Success | Failure:
        """lock(a, b): touching interfaces, neither locked yet. The gripper closes in pick."""

        def what() -> str:
            return f"lock({list(a)}, {list(b)})"

        if WORKER_TOOL in (a, b):
            return Failure(f"{what()}: the gripper locks only by pick")
        for p in (a, b):
            if p in state.partner:
                return Failure(f"{what()}: {list(p)} is already locked to {list(state.partner[p])}")
        if not state.touching(a, b):
            return Failure(f"{what()}: the faces are not touching interfaces")
        state.add_lock(a, b)
        return APPLIED

    def unlock(self, state: WorldState, a: Port, b: Port) -> Success | Failure:
        """unlock(a, b): the lock exists and opening it leaves nothing floating."""

        def what() -> str:
            return f"unlock({list(a)}, {list(b)})"

        if not state.locked(a, b):
            return Failure(f"{what()}: not locked")
        if state.jammed and frozenset((a, b)) in state.jammed:
            return Failure(f"{what()}: the lock is jammed (reported by the arm)")
        if not state.remove_lock(a, b):
            return Failure(f"{what()}: modules would float (nothing else holds them)")
        return APPLIED

    def _reach(
        self, state: WorldState, cell: Cell, face: int, held: str | None
    ) -> tuple[float, ...] | Failure:
        pose = state.pose
        if not self.kin.reaches(pose, cell, face):
            return Failure(
                f"face {FACE_NAMES[face]} at {list(cell)} is outside the workspace "
                f"from {pose.to_json()}"
            )
        joints = self.kin.confirm(state, pose, cell, face, held)
        if joints is None:
            return Failure(f"no collision-free IK for face {FACE_NAMES[face]} at {list(cell)}")
        return joints


def place_problem(
    state: WorldState, module: str, cell: Cell, rot: int, around: Neighbours | None = None
) -> str | None:
    """Why the held `module` cannot be placed at `cell` with rotation `rot` by the symbolic
    rules (target empty with three empty neighbours, gripper cell empty, no payload facing
    it, its own payloads facing empty cells), or None: the part of `place`'s precondition
    that needs no kinematics, which the heuristics also use to rate cells (`around`:
    `state.around(cell)`, if the caller has it)."""
    other = state.occupant.get(cell)
    if other is not None and other != module:
        return f"cell is occupied by {other}"
    if around is None:
        around = state.around(cell)
    free = state.empty_neighbours(cell, ignore=module, around=around)
    if free < 3:
        return f"only {free} empty neighbour cells, need 3"
    grasped = state.grasped_face()
    if grasped is not None:
        grip = around[world_face(rot, grasped)]
        if grip is not None and grip != module:
            return f"{grip} is where the gripper would be"
    blocked = state.payload_facing(cell, ignore=module, around=around)
    if blocked:
        return f"cell must stay empty: {blocked}"
    facing = state.payloads_blocked(module, cell, rot, around)
    if facing:
        local, front = facing[0]
        return f"payload {state.specs[module].faces[local]!r} would face {front}"
    return None
