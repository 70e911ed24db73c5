"""Arm motion for a task plan: a collision-free joint path for every pick and place, and a
stow before every position_servicer (paper section 4: the task plan checks only end poses).

`MotionPlanner.paths` replays a plan's steps from the world it starts in. The arm goes from
its joints to the next step's: to the stow configuration of the arm file at a
position_servicer when it carries nothing (a carrying arm rides along as it is); then the
servicer body moves to the new pose, straight or round the client, crossing no module
(nor may the riding arm's links and carried module hit one on the way); to
the step's joints at a pick or a place, the carried module in the gripper. Each
motion is kin_core's `JointPathPlanner`: the straight joint path if it is free, else a retreat
along the face's normal and an approach through the stow configuration, else RRTConnect; the
scene is every module near the base (payload keep-outs included), the carried one held as it
was picked. A place's joints are first turned about the gripper's axis so that the module
lands square in its cell with its orientation (the task plan leaves that roll free).

A motion that cannot be found blocks its step from its servicer pose (`Blocked`): the planner
(`planner.plan_goals` with a motion planner) then plans again with `MotionBlocks` refusing
that (pose, target) as an unreachable face is refused, and the search looks elsewhere.
"""

from __future__ import annotations

import copy
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from oos import kin_core
from oos.executive.domain.kinematics import Kinematics, RefusingKinematics
from oos.executive.domain.motion_geometry import (
    Rider,
    Vector,
    base_of,
    body_route,
    face_normal,
    landing_joints,
    module_frame,
    scene_of,
)
from oos.executive.domain.occupancy_mirror import payload_bits
from oos.executive.world.geometry import Cell, Face, face_index, rot_from_rpy, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WorldState

Question = tuple[ServicerPose, Cell, Face, str | None]
"""What `Kinematics.confirm` is asked for a step: pose, target cell and world face, the
module carried (None at a pick)."""

DECIMALS = 6
"""Joint angles in paths are rounded as the steps' own joints are (radians)."""
MOTIONS_KEPT = 4096
"""Motions (paths and failures) a MotionPlanner remembers by their whole problem."""


@dataclass(frozen=True)
class Blocked:
    """A step whose motion was not found: `question` is refused from now on. `question` is
    None when no step can be blocked (the arm cannot leave its start joints)."""

    question: Question | None
    reason: str


@dataclass
class MotionStart:
    """What motion needs of the world a plan starts in (taken before the search changes it)."""

    modules: dict[str, tuple[Cell, int]]  # module -> (cell, grid rotation)
    faces: dict[str, tuple[str, ...]]  # module -> face kinds, local faces in FACES order
    pose: ServicerPose
    held: tuple[str, int] | None  # the module the gripper holds and its local face
    joints: Vector

    @classmethod
    def of(cls, state: WorldState, joints: Vector) -> MotionStart:
        grasped = state.grasped_face()
        held = state.taken()
        return cls(
            {m: (state.cell_of[m], state.rot_of[m]) for m in sorted(state.cell_of)},
            {m: spec.faces for m, spec in state.specs.items()},
            state.pose,
            None if held is None or grasped is None else (held, grasped),
            joints,
        )


@dataclass
class _Arm:
    """Where the replayed arm is: its joints, pose, the carried module, the face it touches."""

    q: Vector
    pose: ServicerPose
    held: tuple[str, kin_core.GraspedModule] | None = None  # the carried module, its grasp
    touching: str | None = None  # module whose face the gripper touches (not carried)
    normal: Vector | None = None  # the way out of the last pick or place (outward normal)
    last: Question | None = None  # the question of the last pick or place
    pending: str | None = None  # why the next pick or place is blocked (the body's move)


RRT_ITERATIONS = 500
"""RRTConnect iterations per motion: the paths of the paper's plans need at most a few
dozen, and a motion with none is refused after these rather than after the time limit,
so that the answer does not depend on the machine's speed."""


def planner_options() -> kin_core.JointPathPlannerOptions:
    """kin_core's defaults, with `RRT_ITERATIONS`."""
    options = kin_core.JointPathPlannerOptions()
    options.max_iterations = RRT_ITERATIONS
    return options


@dataclass
class MotionPlanner:
    """Joint paths for the steps of task plans, for one arm (deterministic)."""

    arm_file: kin_core.ArmFile
    edge: float
    options: kin_core.JointPathPlannerOptions = field(default_factory=planner_options)

    def __post_init__(self) -> None:
        self.arm = self.arm_file.model
        self.stow: Vector = np.round(self.arm_file.stow, DECIMALS)
        self.planner = kin_core.JointPathPlanner(self.arm, self.options)
        self.ik = kin_core.IkSolver(self.arm)
        self.checker = kin_core.JointPathChecker(self.arm)
        self.known: dict[Hashable, list[list[float]] | str] = {}
        """Motions planned so far by their problem (`_Replay._key`), path or failure."""
        self.routes: dict[Hashable, list[list[float]] | None] = {}
        """The servicer body's ways found so far, by start, goal and module cells."""

    def paths(
        self, start: MotionStart, steps: Sequence[dict[str, Any]]
    ) -> list[dict[str, Any]] | Blocked:
        """`steps` with their paths (`path`: joint configurations from the arm's joints
        before the step to those after, both included; empty when the arm does not move) and
        the places' landing joints, or the first step whose motion was not found."""
        r = _Replay(self, start)
        out: list[dict[str, Any]] = []
        for i, step in enumerate(steps):
            s = copy.deepcopy(dict(step))
            op = s["op"]
            got: str | None = None
            if op == "position_servicer":
                got = r.position_servicer(s)
            elif op == "pick":
                got = r.pick(s)
            elif op == "place":
                got = r.place(s)
            if got is not None:
                question = r.arm.last if op == "position_servicer" else r.question
                return Blocked(question, f"step {i} {op}: {got}")
            out.append(s)
        return out


class _Replay:
    """The world and the arm while a plan's steps are replayed (MotionPlanner.paths)."""

    def __init__(self, mp: MotionPlanner, start: MotionStart) -> None:
        self.mp = mp
        self.faces = start.faces
        self.rot = {m: r for m, (_, r) in start.modules.items()}
        self.cell = {m: c for m, (c, _) in start.modules.items()}
        self.ids = {m: i for i, m in enumerate(sorted(start.modules))}
        self.occupancy = kin_core.CellOccupancy()
        for m, c in self.cell.items():
            self.occupancy.occupy(list(c), self.ids[m], payload_bits(self.faces[m], self.rot[m]))
        self.arm = _Arm(np.round(start.joints, DECIMALS), start.pose)
        self.question: Question | None = None
        if start.held is not None:
            module, local = start.held
            self.grasped = local
            self._take(module, held_already=True)
        else:
            self.grasped = -1
            self._touching_at_start()

    # -- the steps -----------------------------------------------------------------------
    def position_servicer(self, s: dict[str, Any]) -> str | None:
        """Stow the empty arm (a carrying arm rides along as it is: a stowed arm would hold
        the module against its own links or, at the new pose, against the client), then
        move the body; a body move across a module blocks the next step."""
        pose = ServicerPose.from_json(s["pose"])
        if self.arm.held is not None:  # arm and module ride along as they are
            s["path"], why = [], None
        else:
            why = self._move(s, self.mp.stow, None)
        if why is not None:
            return f"no stow from the last configuration: {why}"
        held = self.arm.held
        cells = [c for m, c in self.cell.items() if held is None or m != held[0]]
        key: Hashable = ("route", self.arm.pose, pose, tuple(sorted(cells)))
        rider = None
        if held is not None:  # the links and the module ride along: they count too
            rots = tuple(sorted(self.rot.items()))
            key = (key, self.arm.q.tobytes(), held[0], held[1].pose_in_tool.tobytes(), rots)
            if key not in self.mp.routes:
                rider = Rider.of(self.mp.arm, self.occupancy, cells, self.arm.pose,
                                 self.mp.edge, self.arm.q, held[1])  # fmt: skip
        if key not in self.mp.routes:
            self.mp.routes[key] = body_route(
                self.mp.arm, cells, self.mp.edge, self.arm.pose, pose, rider
            )
        via = self.mp.routes[key]
        if via is None:
            what = "servicer body" if held is None else "servicer body and the carried module"
            self.arm.pending = f"no way for the {what} to {pose.to_json()}"
        s["via"] = via or []
        self.arm.pose, self.arm.touching, self.arm.normal = pose, None, None
        return None

    def pick(self, s: dict[str, Any]) -> str | None:
        module = s["module"]
        local = face_index(s["face"])
        cell = self.cell[module]
        self.question = (self.arm.pose, cell, world_face(self.rot[module], local), None)
        if self.arm.pending is not None:
            return self.arm.pending
        why = self._move(s, np.array(s["joints"], dtype=float), module)
        if why is not None:
            return why
        self.grasped = local
        self._take(module)
        self.arm.last = self.question
        return None

    def place(self, s: dict[str, Any]) -> str | None:
        held = self.arm.held
        assert held is not None, "a place without a module in the gripper"
        module, grasp = held
        cell: Cell = tuple(s["cell"])
        rot = rot_from_rpy(list(s["orientation"]))
        self.question = (self.arm.pose, cell, world_face(rot, self.grasped), module)
        if self.arm.pending is not None:
            return self.arm.pending
        base = base_of(self.arm.pose, self.mp.edge)
        goal = module_frame(cell, rot, self.arm.pose.cell, self.mp.edge)
        scene = self._scene()
        task = np.array(s["joints"], dtype=float)
        q = landing_joints(self.mp.arm, self.mp.ik, scene, base, task, goal, grasp.pose_in_tool)
        if q is None:
            return f"no joints put {module} square in {list(cell)}"
        q = np.round(q, DECIMALS)
        s["joints"] = q.tolist()
        why = self._move(s, q, None)
        if why is not None:
            return why
        self.cell[module], self.rot[module] = cell, rot
        self.occupancy.occupy(list(cell), self.ids[module], payload_bits(self.faces[module], rot))
        self.arm.held, self.arm.touching = None, module
        self.arm.normal = face_normal(base, self.mp.arm, q)
        self.arm.last = self.question
        return None

    # -- the motions ---------------------------------------------------------------------
    def _move(self, s: dict[str, Any], goal: Vector, goal_touch: str | None) -> str | None:
        """Plans the arm from its joints to `goal` (the step's joints, or the stow at a
        position_servicer) and puts the path in the step; why not. It leaves the face it
        touches along that face's normal and comes in along the goal face's."""
        a = self.arm
        if np.array_equal(a.q, goal):  # a stow is said even so: the arm rides stowed
            s["path"] = [goal.tolist()] if s["op"] == "position_servicer" else []
            return None
        base = base_of(a.pose, self.mp.edge)
        touched = [self.ids[m] for m in (a.touching, goal_touch) if m is not None]
        grasp = a.held[1] if a.held is not None else None
        stow = s["op"] == "position_servicer"
        goal_normal = None if stow else face_normal(base, self.mp.arm, goal)
        key = self._key(a, goal, goal_normal, touched)
        got = self.mp.known.get(key)
        if got is None:
            plan = self.mp.planner.plan(
                self._scene(), base, a.q, goal, grasp, touched, a.normal, goal_normal,
                self.mp.stow,
            )  # fmt: skip
            if plan.success:
                path = np.round(plan.path, DECIMALS)
                path[0], path[-1] = a.q, goal
                got = path.tolist()
            else:
                got = plan.failure
            if len(self.mp.known) >= MOTIONS_KEPT:
                self.mp.known.clear()
                self.mp.routes.clear()
            self.mp.known[key] = got
        if isinstance(got, str):
            return got
        s["path"] = got
        a.q, a.normal = goal, None
        return None

    def _key(
        self, a: _Arm, goal: Vector, goal_normal: Vector | None, touched: list[int]
    ) -> Hashable:
        """Everything a motion depends on: joints, pose, the modules where they are, the
        grasp, the faces touched and the normals (a task planned again repeats most)."""
        grasp = None if a.held is None else (a.held[0], a.held[1].pose_in_tool.tobytes())
        normals = tuple(None if n is None else n.tobytes() for n in (a.normal, goal_normal))
        world = tuple(sorted((m, c, self.rot[m]) for m, c in self.cell.items()))
        return (a.q.tobytes(), goal.tobytes(), a.pose, world, grasp, tuple(touched), normals)

    def _scene(self) -> kin_core.CollisionScene:
        return scene_of(self.mp.arm, self.occupancy, self.arm.pose.cell, self.mp.edge)

    def _touching_at_start(self) -> None:
        """A plan may start with the gripper at a module's face (it has just let go): that
        module is the one it touches, and it leaves along that face's normal."""
        a = self.arm
        base = base_of(a.pose, self.mp.edge)
        hit = self.mp.checker.check(self._scene(), base, np.array([a.q, a.q]))
        tool = f"link {self.mp.arm.description.tool.name}"
        number = hit.obstacle.removeprefix("module ")
        if hit.ok or hit.part != tool or not number.isdigit():
            return
        names = {i: m for m, i in self.ids.items()}
        a.touching = names.get(int(number))
        a.normal = face_normal(base, self.mp.arm, a.q) if a.touching is not None else None

    def _take(self, module: str, held_already: bool = False) -> None:
        """The gripper takes `module` at its cell: it leaves the scene and rides along.
        `held_already`: the plan starts with it in the gripper, perhaps far from its cell
        (the servicer moved since the pick): it is in front of the gripper, turned as the
        world state says."""
        a = self.arm
        base = base_of(a.pose, self.mp.edge)
        gripper = base @ self.mp.arm.forward(a.q)
        frame = module_frame(self.cell[module], self.rot[module], a.pose.cell, self.mp.edge)
        if held_already:
            frame[:3, 3] = gripper[:3, 3] + 0.5 * self.mp.edge * gripper[:3, 2]
        in_tool = np.linalg.inv(gripper) @ frame
        size = [self.mp.edge] * 3
        grasp = kin_core.GraspedModule(in_tool, size, self.ids[module])
        self.occupancy.vacate(list(self.cell[module]))
        a.held, a.touching = (module, grasp), None
        a.normal = face_normal(base, self.mp.arm, a.q)  # it leaves its slot along this


class MotionBlocks(RefusingKinematics):
    """A `Kinematics` that refuses the (pose, target) questions whose motion was not found,
    as if IK had found no collision-free configuration there; the rest is `inner`'s."""

    def __init__(self, inner: Kinematics) -> None:
        super().__init__(inner)
        self.blocked: set[Question] = set()

    def refuses(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> bool:
        return (pose, cell, face, held) in self.blocked


def motion_for(kin: Kinematics) -> MotionPlanner | None:
    """A motion planner for the arm of `kin` (an ArmKinematics, possibly wrapped in
    `inner`s), or None for kinematics without an arm (symbolic, test stand-ins)."""
    k: Any = kin
    while k is not None:
        arm = getattr(k, "arm_file", None)
        if isinstance(arm, kin_core.ArmFile):
            return MotionPlanner(arm, float(k.edge))
        k = getattr(k, "inner", None)
    return None
