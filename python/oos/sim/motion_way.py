"""The servicer body's way at a position_servicer, as the arm stub checks it in its true
world (oos.sim.motion): straight, or leg by leg through the step's `via`, the base turning
about the client x axis on the middle leg. The body may cross no module; a carrying arm
rides along it at its joints, sampled by `frames`. kin_core and msgs only, as the stub.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from oos import kin_core, msgs
from oos.sim.oracle.geometry import cell_of

Vector = NDArray[np.float64]
BODY_STEP = 0.01
"""Largest move (m) of a point of the servicer body (or of a riding arm and its module)
between two checked samples."""
FLUSH = 0.001
"""A body flush with a module is not in it: module boxes of the body check are this much
smaller each side."""


def body_hit(
    arm: kin_core.ArmModel,
    at: Mapping[str, tuple[int, int, int]],
    held: str | None,
    edge: float,
    old: Mapping[str, Any],
    step: msgs.PositionServicer,
) -> str | None:
    """The module the servicer body crosses on its way from `old` to `step.pose` (straight,
    or leg by leg through `step.via`, the base turning about the client x axis on the middle
    leg, the short way round), or None."""
    new = {"cell": step.pose.cell, "offset": step.pose.offset, "orientation": step.pose.orientation}
    origin = edge * np.array(cell_of(old["cell"]), dtype=float)
    points = [_position(old, edge), *(np.array(p, dtype=float) for p in step.via)]
    points.append(_position(new, edge))
    o0, o1 = int(old["orientation"]), int(step.pose.orientation)
    middle = (len(points) - 1) // 2
    boxes = [(m, edge * np.array(c, dtype=float) - origin) for m, c in sorted(at.items())]
    boxes = [(m, c) for m, c in boxes if m != held]
    scene = _boxes(arm, [c for _, c in boxes], edge)
    body = arm.description.servicer_body
    reach = float(np.linalg.norm(np.abs(body.center) + 0.5 * body.size))
    for k in range(len(points) - 1):
        turn = (o0 if k <= middle else o1, o1 if k >= middle else o0)
        frame = _leg(scene, points[k] - origin, points[k + 1] - origin, turn, reach)
        if frame is not None:
            for m, c in boxes:
                if _boxes(arm, [c], edge).body_collides(frame):
                    return m
            return "a module"
    return None


def route(
    old: Mapping[str, Any], step: msgs.PositionServicer, edge: float
) -> list[tuple[Vector, float]]:
    """The body's way: its corner base positions (client frame, m) with the base's turn
    about the client x axis there (rad): straight, or through `step.via`, the base turning
    the short way round on the middle leg."""
    new = {"cell": step.pose.cell, "offset": step.pose.offset, "orientation": step.pose.orientation}
    points = [_position(old, edge), *(np.array(p, dtype=float) for p in step.via)]
    points.append(_position(new, edge))
    o0, o1 = int(old["orientation"]), int(step.pose.orientation)
    a0 = math.radians(45.0) * o0
    a1 = a0 + math.radians(45.0) * ((o1 - o0 + 4) % 8 - 4)
    middle = (len(points) - 1) // 2
    return [(p, a0 if k <= middle else a1) for k, p in enumerate(points)]


def ride_reach(arm: kin_core.ArmModel, q: Vector, grasp: kin_core.GraspedModule | None) -> float:
    """How far from the base any point of the links at `q` or of the carried module is."""
    out = max(
        max(float(np.linalg.norm(a)), float(np.linalg.norm(b))) + r for a, b, r in arm.capsules(q)
    )
    if grasp is not None:
        centre = (arm.forward(q) @ grasp.pose_in_tool)[:3, 3]
        out = max(out, float(np.linalg.norm(centre) + 0.5 * np.linalg.norm(grasp.size)))
    return out


def frames(p: Vector, q: Vector, a0: float, a1: float, reach: float) -> list[Vector]:
    """Base frames along the straight leg `p` -> `q` turning from `a0` to `a1` about x, so
    that no point within `reach` of the base moves more than BODY_STEP between two."""
    n = max(1, math.ceil((float(np.linalg.norm(q - p)) + abs(a1 - a0) * reach) / BODY_STEP))
    out = []
    for i in range(n + 1):
        t = i / n
        a = (1 - t) * a0 + t * a1
        c, s = math.cos(a), math.sin(a)
        frame = np.eye(4)
        frame[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        frame[:3, 3] = (1 - t) * p + t * q
        out.append(frame)
    return out


def _boxes(arm: kin_core.ArmModel, centres: list[Vector], edge: float) -> kin_core.CollisionScene:
    scene = kin_core.CollisionScene(arm)
    for c in centres:
        scene.add_box(c, [edge - 2 * FLUSH] * 3)
    return scene


def _position(pose: Mapping[str, Any], edge: float) -> Vector:
    c = np.array(cell_of(pose["cell"]), dtype=float)
    o = np.array(pose.get("offset", (0, 0, 0)), dtype=float)
    out: Vector = edge * (c + 0.5 * o)
    return out


def _leg(
    scene: kin_core.CollisionScene, p: Vector, q: Vector, turn: tuple[int, int], reach: float
) -> Vector | None:
    """The first base frame at which the body overlaps a box of `scene` on the straight leg
    `p` -> `q` (turning from orientation `turn[0]` to `turn[1]`), or None."""
    angle = math.radians(45.0) * ((turn[1] - turn[0] + 4) % 8 - 4)
    n = max(1, math.ceil((float(np.linalg.norm(q - p)) + abs(angle) * reach) / BODY_STEP))
    for i in range(n + 1):
        t = i / n
        a = math.radians(45.0) * turn[0] + t * angle
        c, s = math.cos(a), math.sin(a)
        frame = np.eye(4)
        frame[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        frame[:3, 3] = (1 - t) * p + t * q
        if scene.body_collides(frame):
            return frame
    return None
