"""The simulated arm's motion: it follows each commanded path and checks it in the TRUE world.

Why the stub checks motion itself: the planner checks its paths in its model of the world;
the stub's truth may differ (a module elsewhere), and a plan without paths (`oos.plan/1`, or
planned without motion) moves the arm straight in joint space. So every motion the arm makes
is checked here with kin_core alone, independently of the executive: the path as the arm
runs it (its current joints first, then the commanded `path`, then the step's joints; at a
position_servicer the path ends where the arm rides, empty: it rides as it is), sampled by
`JointPathChecker` (no point of a link or of the carried module moves more than 1 cm between
samples) against the true scene: every module a box, payload faces keep-out boxes, the
carried module in the gripper as it was grasped. At a position_servicer the servicer body
then moves straight (or by way of `via`) to the new pose and may cross no module; a carrying
arm rides along at its joints, its links and the carried module checked against the true
scene at samples of the body's way (no point of them moves more than 1 cm between two). A place
must put the module square in its cell with its orientation. A failed check fails the step
with EXECUTION_ERROR and a `msgs.MotionCollision` naming what hits what; the world and the
arm stay as they were.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from oos import kin_core, msgs
from oos.kin_core.workspace import offset_index
from oos.sim.motion_way import body_hit, frames, ride_reach, route
from oos.sim.oracle.arm import occupancy
from oos.sim.oracle.geometry import cell_of, rotation
from oos.sim.oracle.world import World

Vector = NDArray[np.float64]
LANDING = (1e-3, 1e-2)
"""How far (m, rad) a placed module may be from its cell's centre and orientation."""


@dataclass(frozen=True)
class Refusal:
    """Why a motion was not made: the message, and the fault when something collides."""

    message: str
    fault: msgs.MotionCollision | None = None


class ArmMotion:
    """The arm's joints and grasp, and the check of each motion (one thread at a time)."""

    def __init__(self, arm: kin_core.ArmFile, edge: float) -> None:
        self.arm = arm.model
        self.stow: Vector = np.array(arm.stow, dtype=float)
        self.edge = edge
        self.checker = kin_core.JointPathChecker(self.arm)
        self.joints: Vector = self.stow.copy()
        self.grasp: kin_core.GraspedModule | None = None
        self.touching: str | None = None  # the module whose face the gripper is at
        self.checking = True

    @classmethod
    def of(cls, kin: object) -> ArmMotion | None:
        """The motion of the arm of `kin` (its `arm` file and workspace `model`'s edge, as
        the oracle's ArmChecks has them), or None for kinematics without an arm."""
        arm, model = getattr(kin, "arm", None), getattr(kin, "model", None)
        if isinstance(arm, kin_core.ArmFile) and isinstance(model, kin_core.WorkspaceModel):
            return cls(arm, model.edge)
        return None

    def refuses(
        self, world: World, step: msgs.Step, rules: Callable[[], str | None]
    ) -> Refusal | None:
        """`follow`, but only for a step the rules allow (`rules()`: why not, or None), so
        that a step the rules refuse is answered by them; the refusal, or None when the arm
        has moved."""
        if not isinstance(step, msgs.PositionServicer | msgs.Pick | msgs.Place):
            return None
        if rules() is not None:
            return None
        return self.follow(world, step)

    def joints_now(self) -> tuple[float, ...]:
        """The arm's joints to report: where its last motion left it."""
        return tuple(float(q) for q in self.joints)

    def follow(self, world: World, step: msgs.Step, check: bool = True) -> Refusal | None:
        """Checks `step`'s motion in `world` (before the step) and, if it is free, moves
        the arm along it; the refusal otherwise (nothing changes). `check=False` moves the
        arm without looking (for a bench that counts what a replay would hit)."""
        self.checking = check
        if world.grasp is not None and self.grasp is None:  # held since before a restart
            self._grasp(world, world.grasp[0], held_already=True)
        if world.grasp is None and self.touching is None:  # at a face since a restart?
            self.touching = self._touching_at(world)
        if isinstance(step, msgs.PositionServicer):
            return self._position(world, step)
        if isinstance(step, msgs.Pick | msgs.Place):
            return self._arm_step(world, step)
        return None

    # -- the steps -----------------------------------------------------------------------
    def _position(self, world: World, step: msgs.PositionServicer) -> Refusal | None:
        """The arm along the path at the old pose (to the stow; empty: it stays as it is),
        then the body to the new one."""
        ids = _ids(world)
        held = world.grasp[0] if world.grasp else None
        goal = np.array(step.path[-1], dtype=float) if step.path else self.joints
        got = self._check(world, ids, step.path, goal, held, [])
        if got is not None:
            return got
        hit = (
            body_hit(self.arm, world.at, held, self.edge, world.pose, step)
            if self.checking
            else None
        )
        if hit is not None:
            return Refusal(
                f"the servicer body's move to {list(step.pose.cell)} hits {hit}",
                msgs.MotionCollision(part="servicer body", obstacle=hit),
            )
        if held is not None and self.checking:
            got = self._ride(world, ids, held, step)
            if got is not None:
                return got
        self.joints, self.touching = goal, None
        return None

    def _ride(
        self, world: World, ids: dict[str, int], held: str, step: msgs.PositionServicer
    ) -> Refusal | None:
        """The carrying arm rides along the body's way at its joints: its links and the
        carried module, checked in the true scene at samples of the way (`motion_way.frames`)."""
        way = route(world.pose, step, self.edge)
        origin = self.edge * np.array(cell_of(world.pose["cell"]), dtype=float)
        far = max(float(np.linalg.norm(p - origin)) for p, _ in way) / self.edge
        radius = kin_core.motion_radius_cells(self.arm, self.edge) + far + 1.0
        scene = kin_core.CollisionScene(self.arm)
        occ = occupancy(world, ids, held)
        kin_core.add_module_boxes(
            scene, occ, list(cell_of(world.pose["cell"])), self.edge, -1, radius
        )
        grasp = self.grasp
        reach = ride_reach(self.arm, self.joints, grasp)
        still = np.array([self.joints, self.joints])
        names = {i: m for m, i in ids.items()}
        for k in range(len(way) - 1):
            (p, a0), (q, a1) = way[k], way[k + 1]
            for frame in frames(p - origin, q - origin, a0, a1, reach):
                result = self.checker.check(scene, frame, still, grasp)
                if not result.ok:
                    part, obstacle = _named(result.part, names), _named(result.obstacle, names)
                    return Refusal(
                        f"the carrying arm rides to {list(step.pose.cell)}: {part} hits "
                        f"{obstacle} (leg {k + 1} of {len(way) - 1})",
                        msgs.MotionCollision(part=part, obstacle=obstacle),
                    )
        return None

    def _arm_step(self, world: World, step: msgs.Pick | msgs.Place) -> Refusal | None:
        ids = _ids(world)
        goal = np.array(step.joints, dtype=float) if step.joints else self.joints
        base = _base(world.pose, self.edge)
        if isinstance(step, msgs.Pick):
            got = self._check(world, ids, step.path, goal, None, [step.module])
            if got is not None:
                return got
            self.joints, self.touching = goal, None
            self._grasp(world, step.module)
            return None
        got = self._check(world, ids, step.path, goal, step.module, [])
        if got is not None:
            return got
        landed = self._landing(world, step, base, goal)
        if landed is not None:
            return Refusal(landed)
        self.joints, self.touching, self.grasp = goal, step.module, None
        return None

    def _grasp(self, world: World, module: str, held_already: bool = False) -> None:
        """The gripper holds `module` where it stands, at the arm's joints (`held_already`:
        it has been in the gripper, perhaps since before the servicer moved: in front of the
        gripper, turned as the world says)."""
        gripper = _base(world.pose, self.edge) @ self.arm.forward(self.joints)
        frame = _module_frame(world, module, self.edge)
        if held_already:
            frame[:3, 3] = gripper[:3, 3] + 0.5 * self.edge * gripper[:3, 2]
        in_tool = np.linalg.inv(gripper) @ frame
        self.grasp = kin_core.GraspedModule(in_tool, [self.edge] * 3, _ids(world)[module])

    def _touching_at(self, world: World) -> str | None:
        """The module whose face the gripper is at now (the tool touches its box), if any."""
        ids = _ids(world)
        scene = kin_core.CollisionScene(self.arm)
        occ = occupancy(world, ids)
        kin_core.add_module_boxes(scene, occ, list(cell_of(world.pose["cell"])), self.edge)
        hit = self.checker.check(scene, _base(world.pose, self.edge), np.array([self.joints] * 2))
        number = hit.obstacle.removeprefix("module ")
        if hit.ok or hit.part != f"link {self.arm.description.tool.name}" or not number.isdigit():
            return None
        return {i: m for m, i in ids.items()}.get(int(number))

    # -- the checks ----------------------------------------------------------------------
    def _check(
        self,
        world: World,
        ids: dict[str, int],
        path: Sequence[Sequence[float]],
        goal: Vector,
        held: str | None,
        touch: list[str],
    ) -> Refusal | None:
        """The arm's run from its joints through `path` to `goal`, in the true scene."""
        run = _dedupe([self.joints, *(np.array(q, dtype=float) for q in path), goal])
        if len(run) < 2 or not self.checking:
            return None
        if any(len(q) != self.arm.dof for q in run):
            return Refusal(f"the path's configurations need {self.arm.dof} joints")
        scene = kin_core.CollisionScene(self.arm)
        occ = occupancy(world, ids, held)
        kin_core.add_module_boxes(scene, occ, list(cell_of(world.pose["cell"])), self.edge)
        touched = [ids[m] for m in [*touch, self.touching] if m is not None and m in ids]
        grasp = self.grasp if held is not None else None
        base = _base(world.pose, self.edge)
        result = self.checker.check(scene, base, np.array(run), grasp, touched)
        if result.ok:
            return None
        names = {i: m for m, i in ids.items()}
        part, obstacle = _named(result.part, names), _named(result.obstacle, names)
        return Refusal(
            f"the arm's motion collides: {part} hits {obstacle} "
            f"(segment {result.segment} of {len(run) - 1}, at {result.fraction:.0%})",
            msgs.MotionCollision(part=part, obstacle=obstacle),
        )

    def _landing(self, world: World, step: msgs.Place, base: Vector, goal: Vector) -> str | None:
        """Why the module, held as grasped, would not sit square in its cell at `goal`."""
        if self.grasp is None or not self.checking:
            return None
        frame = base @ self.arm.forward(goal) @ self.grasp.pose_in_tool
        centre = self.edge * (
            np.array(step.cell, dtype=float) - np.array(cell_of(world.pose["cell"]))
        )
        want = rotation(step.orientation)
        off = float(np.linalg.norm(frame[:3, 3] - centre))
        turn = float(np.linalg.norm(frame[:3, :3] - want))
        if off <= LANDING[0] and turn <= LANDING[1]:
            return None
        return (
            f"the place joints leave {step.module} {off * 1e3:.1f} mm from the centre of "
            f"{list(step.cell)} and off its orientation {list(step.orientation)}"
        )


# -- the world as kin_core sees it ---------------------------------------------------------
def _ids(world: World) -> dict[str, int]:
    return {m: i for i, m in enumerate(sorted(world.at))}


def _offset(pose: Mapping[str, Any]) -> tuple[int, int, int]:
    ox, oy, oz = pose.get("offset", (0, 0, 0))
    return (int(ox), int(oy), int(oz))


def _base(pose: Mapping[str, Any], edge: float) -> Vector:
    """The arm base in the frame of the pose's cell."""
    return kin_core.base_transform(
        [0, 0, 0], offset_index(_offset(pose)), int(pose["orientation"]), edge
    )


def _module_frame(world: World, module: str, edge: float) -> Vector:
    frame = np.eye(4)
    frame[:3, :3] = np.asarray(world.rot[module], dtype=float)
    frame[:3, 3] = edge * (
        np.array(world.at[module], dtype=float) - np.array(cell_of(world.pose["cell"]))
    )
    return frame


def _named(text: str, names: dict[int, str]) -> str:
    """`module 3` / `grasped module 3` with the module's id for its number."""
    head, _, number = text.rpartition(" ")
    if head.endswith("module") and number.isdigit() and int(number) in names:
        return f"{head} {names[int(number)]}"
    return text


def _dedupe(run: list[Vector]) -> list[Vector]:
    out: list[Vector] = []
    for q in run:
        if not out or not np.array_equal(out[-1], q):
            out.append(q)
    return out
