"""The geometry of arm motion on the grid: frames, a motion's collision scene, the servicer
body's move and the joints that land a carried module square in its cell.

Frames are those of kin_core's motion scenes: the client frame shifted to the base cell of
the servicer pose (cell c is centred at `edge * (c - base_cell)`); the arm base sits at
`base_transform([0, 0, 0], offset, orientation, edge)` in it, and the gripper at
`base @ arm.forward(q)`, its z axis pointing into the face it holds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from oos import kin_core
from oos.executive.world.geometry import ROTATIONS, Cell
from oos.executive.world.pose import ServicerPose

Matrix4 = NDArray[np.float64]
Vector = NDArray[np.float64]

FLUSH = 0.001
"""A body flush with a module's face is not inside it (docs/domain.md): the module boxes
of the body's check are this much smaller on each side."""
BODY_STEP = 0.01
"""Largest move (m) of any point of the servicer body between two checked samples of its
move from one pose to the next."""


def offset_index(pose: ServicerPose) -> int:
    """kin_core's index 0..7 of the pose's half-cell offset."""
    ox, oy, oz = pose.offset
    return ox + 2 * oy + 4 * oz


def base_of(pose: ServicerPose, edge: float, relative_to: Cell | None = None) -> Matrix4:
    """The arm base of `pose` in the frame of `relative_to`'s cell (default the pose's own)."""
    c = pose.cell if relative_to is None else relative_to
    d = [pose.cell[0] - c[0], pose.cell[1] - c[1], pose.cell[2] - c[2]]
    return kin_core.base_transform(d, offset_index(pose), pose.orientation, edge)


def module_frame(cell: Cell, rot: int, base_cell: Cell, edge: float) -> Matrix4:
    """The frame of a module at `cell` with grid rotation `rot`, in the base cell's frame."""
    frame = np.eye(4)
    frame[:3, :3] = np.array(ROTATIONS[rot], dtype=float)
    frame[:3, 3] = edge * (np.array(cell, dtype=float) - np.array(base_cell, dtype=float))
    return frame


def face_normal(base: Matrix4, arm: kin_core.ArmModel, q: Vector) -> Vector:
    """The outward normal of the face the gripper holds at `q`: minus the gripper's z axis."""
    frame: Matrix4 = base @ arm.forward(q)
    normal: Vector = -frame[:3, 2]
    return normal


def scene_of(
    arm: kin_core.ArmModel,
    occupancy: kin_core.CellOccupancy,
    base_cell: Cell,
    edge: float,
    radius_cells: float = 0.0,
) -> kin_core.CollisionScene:
    """Every module of `occupancy` near `base_cell` as a box tagged with its id, and a
    keep-out box in front of each payload face (`kin_core.add_module_boxes`)."""
    scene = kin_core.CollisionScene(arm)
    kin_core.add_module_boxes(scene, occupancy, list(base_cell), edge, -1, radius_cells)
    return scene


def landing_joints(
    arm: kin_core.ArmModel,
    ik: kin_core.IkSolver,
    scene: kin_core.CollisionScene,
    base: Matrix4,
    q_task: Vector,
    module_goal: Matrix4,
    pose_in_tool: Matrix4,
) -> Vector | None:
    """Joints near `q_task` (the task plan's place joints, which reach the face with a free
    roll) that put the carried module, held at `pose_in_tool`, exactly at `module_goal`:
    its cell and its orientation. First the last joint turned by the roll between the two
    (it turns the gripper about its own z axis), else IK in the scene from `q_task`; None
    when neither works."""
    target = np.linalg.inv(base) @ module_goal @ np.linalg.inv(pose_in_tool)
    reached = arm.forward(q_task)
    turn = reached[:3, :3].T @ target[:3, :3]
    roll = math.atan2(turn[1, 0], turn[0, 0])
    for extra in (0.0, 2 * math.pi, -2 * math.pi):
        q = q_task.copy()
        q[-1] += roll + extra
        if arm.within_limits(q) and _meets(arm.forward(q), target):
            return q
    found = ik.solve_in_scene(target, q_task, scene, base)
    return found.q if found.success and _meets(arm.forward(found.q), target) else None


def _meets(frame: Matrix4, target: Matrix4) -> bool:
    """Within 0.1 mm and 1 mrad of `target`."""
    position = float(np.linalg.norm(frame[:3, 3] - target[:3, 3]))
    rotation = float(np.linalg.norm(frame[:3, :3] - target[:3, :3]))
    return position < 1e-4 and rotation < 1e-3


@dataclass(frozen=True)
class Rider:
    """A carrying arm that rides along the body's move at its joints `q`: its links and the
    carried module may not hit `scene` (the modules, payload keep-outs included, in the frame
    of the start pose's base cell) at any sample of the way."""

    checker: kin_core.JointPathChecker
    scene: kin_core.CollisionScene
    q: Vector
    grasp: kin_core.GraspedModule
    boxes: NDArray[np.float64]  # centres of the boxes of `scene`, for skipping far samples
    half_diagonal: float  # of a box

    @classmethod
    def of(
        cls,
        arm: kin_core.ArmModel,
        occupancy: kin_core.CellOccupancy,
        cells: list[Cell],
        start: ServicerPose,
        edge: float,
        q: Vector,
        grasp: kin_core.GraspedModule,
    ) -> Rider:
        """Every module of `occupancy` (`cells`, the carried one vacated) in the scene."""
        far = max((math.dist(c, start.cell) for c in cells), default=0.0)
        radius = kin_core.motion_radius_cells(arm, edge) + far + 1.0
        scene = scene_of(arm, occupancy, start.cell, edge, radius)
        boxes = []
        for c in cells:
            d = np.array(c, dtype=float) - start.cell
            boxes.append(d)
            found = occupancy.at(list(c))
            for w in range(6):  # the keep-out in front of each payload face
                if found is not None and found[1] & (1 << w):
                    front = d.copy()
                    front[w // 2] += 1.0 if w % 2 == 0 else -1.0
                    boxes.append(front)
        centres = edge * np.array(boxes, dtype=float).reshape(-1, 3)
        half = edge * math.sqrt(3.0) / 2
        return cls(kin_core.JointPathChecker(arm), scene, q, grasp, centres, half)

    def spheres(self, arm: kin_core.ArmModel) -> tuple[Vector, Vector]:
        """Spheres (centres in the base frame, radii) that hold the links at `q` and the
        carried module."""
        centres, radii = [], []
        for a, b, r in arm.capsules(self.q):
            centres.append(0.5 * (np.asarray(a) + np.asarray(b)))
            radii.append(0.5 * float(np.linalg.norm(np.asarray(b) - np.asarray(a))) + r)
        centres.append((arm.forward(self.q) @ self.grasp.pose_in_tool)[:3, 3])
        radii.append(0.5 * float(np.linalg.norm(self.grasp.size)))
        return np.array(centres, dtype=float), np.array(radii, dtype=float)

    def reach(self, arm: kin_core.ArmModel) -> float:
        """How far from the base any point of the links at `q` or of the module can be."""
        centres, radii = self.spheres(arm)
        return float((np.linalg.norm(centres, axis=1) + radii).max())


def body_route(
    arm: kin_core.ArmModel,
    cells: Iterable[Cell],
    edge: float,
    start: ServicerPose,
    goal: ServicerPose,
    rider: Rider | None = None,
) -> list[list[float]] | None:
    """How the servicer body gets from `start` to `goal` without crossing a module: `[]` for
    the straight move, else the two corners (base positions, metres, client frame) of a
    detour that leaves along one of the six axis directions until the body clears every
    module of `cells` (with a `rider`, the arm and its module too), crosses, and comes back
    (the first free of +z -z +y -y +x -x); None when none is free. Each leg is straight,
    the base turning on the middle one (on the straight move, all the way), sampled so that
    no point of the body moves more than BODY_STEP between checks. Payload keep-outs do not
    count for the body: it may not stand in a module (invariant 1), and a module's box is
    FLUSH smaller each side. With a `rider`, the arm's links and the carried module must be
    free of its scene (keep-outs included) too, sampled likewise."""
    a, b = _position(start, edge), _position(goal, edge)
    body = arm.description.servicer_body
    reach = float(np.linalg.norm(np.abs(body.center) + 0.5 * body.size))
    boxes = list(cells)
    scene = kin_core.CollisionScene(arm)
    origin = edge * np.array(start.cell, dtype=float)
    near = float(np.linalg.norm(b - a)) + 2 * reach + 2 * edge
    size = [edge - 2 * FLUSH] * 3
    kept = []
    for c in boxes:
        centre = edge * np.array(c, dtype=float)
        if min(np.linalg.norm(centre - a), np.linalg.norm(centre - b)) <= near:
            scene.add_box(centre - origin, size)
            kept.append(centre - origin)
    centres = np.array(kept, dtype=float).reshape(-1, 3)
    close = reach + edge * math.sqrt(3.0) / 2 + BODY_STEP
    o0, o1 = start.orientation, goal.orientation

    ride_reach = 0.0 if rider is None else rider.reach(arm)
    spheres = (np.zeros((0, 3)), np.zeros(0)) if rider is None else rider.spheres(arm)

    def free(p: Vector, q: Vector, turn_from: int, turn_to: int) -> bool:
        if _leg_hits(scene, p - origin, q - origin, turn_from, turn_to, reach, centres, close):
            return False
        return rider is None or not _ride_hits(
            rider, spheres, p - origin, q - origin, turn_from, turn_to, ride_reach
        )

    if free(a, b, o0, o1):
        return []
    for axis, sign in ((2, 1), (2, -1), (1, 1), (1, -1), (0, 1), (0, -1)):
        out = edge / 2 + max(reach, ride_reach) + 0.05  # the body, arm and module clear
        far = max((sign * edge * c[axis] for c in boxes), default=0.0) + out
        lift = max(0.0, far - sign * a[axis]), max(0.0, far - sign * b[axis])
        p, q = a.copy(), b.copy()
        p[axis] += sign * lift[0]
        q[axis] += sign * lift[1]
        if free(a, p, o0, o0) and free(p, q, o0, o1) and free(q, b, o1, o1):
            return [p.round(6).tolist(), q.round(6).tolist()]
    return None


def _position(pose: ServicerPose, edge: float) -> Vector:
    """The base position of `pose` in the client frame (metres)."""
    return edge * (np.array(pose.cell, dtype=float) + 0.5 * np.array(pose.offset, dtype=float))


def _leg_hits(
    scene: kin_core.CollisionScene,
    p: Vector,
    q: Vector,
    turn_from: int,
    turn_to: int,
    reach: float,
    centres: NDArray[np.float64],
    near: float,
) -> bool:
    """Whether the body moved straight from base position `p` to `q` (turning from
    orientation `turn_from` to `turn_to` the short way) overlaps a box of `scene`. Only the
    samples with a box centre (`centres`) within `near` of the base are asked (no point of
    the body is farther than `reach` from the base, none of a box farther than half its
    diagonal from its centre)."""
    turn = math.radians(45.0) * ((turn_to - turn_from + 4) % 8 - 4)
    travel = float(np.linalg.norm(q - p)) + abs(turn) * reach
    n = max(1, math.ceil(travel / BODY_STEP))
    t = np.arange(n + 1) / n
    bases = p[None, :] + t[:, None] * (q - p)[None, :]
    if len(centres) == 0:
        return False
    gaps = np.linalg.norm(bases[:, None, :] - centres[None, :, :], axis=2).min(axis=1)
    for i in np.flatnonzero(gaps <= near):
        angle = math.radians(45.0) * turn_from + t[i] * turn
        c, s = math.cos(angle), math.sin(angle)
        frame = np.eye(4)
        frame[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        frame[:3, 3] = bases[i]
        if scene.body_collides(frame):
            return True
    return False


def _ride_hits(
    rider: Rider,
    spheres: tuple[Vector, Vector],
    p: Vector,
    q: Vector,
    turn_from: int,
    turn_to: int,
    reach: float,
) -> bool:
    """Whether the riding arm (links and carried module at `rider.q`) hits a box of its scene
    on the body's straight leg `p` -> `q` (as `_leg_hits`), at samples so that no point
    within `reach` of the base moves more than BODY_STEP between two. A sample is asked only
    when one of the rider's `spheres` comes within a box's half diagonal of a box centre."""
    if len(rider.boxes) == 0:
        return False
    turn = math.radians(45.0) * ((turn_to - turn_from + 4) % 8 - 4)
    n = max(1, math.ceil((float(np.linalg.norm(q - p)) + abs(turn) * reach) / BODY_STEP))
    t = np.arange(n + 1) / n
    angles = math.radians(45.0) * turn_from + t * turn
    bases = p[None, :] + t[:, None] * (q - p)[None, :]
    centres, radii = spheres
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    moved = np.empty((n + 1, len(centres), 3))
    moved[:, :, 0] = centres[None, :, 0]
    moved[:, :, 1] = c * centres[None, :, 1] - s * centres[None, :, 2]
    moved[:, :, 2] = s * centres[None, :, 1] + c * centres[None, :, 2]
    moved += bases[:, None, :]
    gaps = np.linalg.norm(moved[:, :, None, :] - rider.boxes[None, None, :, :], axis=3)
    near = (gaps <= radii[None, :, None] + rider.half_diagonal + 1e-6).any(axis=(1, 2))
    still = np.array([rider.q, rider.q])
    for i in np.flatnonzero(near):
        ci, si = math.cos(angles[i]), math.sin(angles[i])
        frame = np.eye(4)
        frame[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, ci, -si], [0.0, si, ci]])
        frame[:3, 3] = bases[i]
        if not rider.checker.check(rider.scene, frame, still, rider.grasp).ok:
            return True
    return False
