"""The kinematic questions the rules ask, as the oracle's operators see them.

`Kinematics` is what an operator needs: can the gripper reach a face (and with what
joints), and which cells the servicer body occupies. `Callables` adapts the two plain
functions the plan validators of the tests pass; `None` kinematics means every face is
reached and the body occupies nothing (the symbolic rules alone). The real arm's answers
come from oos.kin_core directly (`oos.sim.oracle.arm.ArmChecks`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Protocol

from oos.sim.oracle.geometry import Vec, direction_name
from oos.sim.oracle.world import World

Joints = tuple[float, ...]
ReachFn = Callable[[dict[str, Any], Vec, Vec], bool]
"""`reaches(pose_json, cell, world_direction)`: the face is reachable from the pose."""
BodyFn = Callable[[dict[str, Any]], Sequence[Vec]]
"""`body_cells(pose_json)`: the cells the servicer body occupies at the pose."""


class Kinematics(Protocol):
    """The two kinematic checks of docs/domain.md's operators."""

    def reach(self, world: World, cell: Vec, direction: Vec, held: str | None) -> Joints | str:
        """Joints grasping the face of the module at `cell` that faces world `direction`,
        from `world.pose` (`held`: the carried module, at `cell`), or why not."""
        ...

    def body_cells(self, pose: dict[str, Any]) -> Sequence[Vec]:
        """The cells the servicer body occupies at `pose` (JSON form)."""
        ...


class Callables:
    """`Kinematics` over two plain functions; either may be None (always reached / no body)."""

    def __init__(self, reaches: ReachFn | None = None, body_cells: BodyFn | None = None) -> None:
        self._reaches = reaches
        self._body = body_cells

    def reach(self, world: World, cell: Vec, direction: Vec, held: str | None) -> Joints | str:
        if self._reaches is None or self._reaches(world.pose, cell, direction):
            return ()
        return f"not reachable (facing world {direction_name(direction)})"

    def body_cells(self, pose: dict[str, Any]) -> Sequence[Vec]:
        return () if self._body is None else self._body(pose)
