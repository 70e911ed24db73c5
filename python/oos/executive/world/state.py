"""The mutable world state the planner works on (docs/domain.md, paper section 6.2).

`WorldState` is put together from one part per concept, each in its own module:
- `occupancy`: where modules stand, by cell and by coarse block, and the watchers told of
  every change (the kinematics keeps its C++ copy of the occupancy in step that way);
- `contacts`: what touches what (interface faces, payloads, empty neighbour cells);
- `lock_graph`: the locks, the grasp and the anchor as a graph;
- `support_tree`: invariant 2, "nothing floats", kept with a spanning tree of that graph;
- `undo_log`: every mutation appends its inverse, so the HTN engine backtracks with
  `mark()` / `undo_to(mark)` and never copies the world.
The parts are base classes of one object (not objects of their own) so that a predicate
is one attribute lookup away, as it was when they were one class: the planner asks
millions of them.
"""

from __future__ import annotations

from collections.abc import Mapping

from oos.executive.world.contacts import Contacts
from oos.executive.world.geometry import Cell, neighbour
from oos.executive.world.occupancy import BLOCK, Neighbours, OccupancyWatcher, block_of
from oos.executive.world.ports import (
    INTERFACE,
    RESERVED_IDS,
    SERVICER,
    WORKER_TOOL,
    ModuleSpec,
    Port,
    node_of,
)
from oos.executive.world.pose import ServicerPose
from oos.executive.world.support_tree import SupportTree

__all__ = [
    "BLOCK",
    "INTERFACE",
    "RESERVED_IDS",
    "SERVICER",
    "WORKER_TOOL",
    "ModuleSpec",
    "Neighbours",
    "OccupancyWatcher",
    "Port",
    "WorldState",
    "block_of",
    "node_of",
]


class WorldState(Contacts, SupportTree):
    """Grid, modules, locks, anchor, grasp and servicer pose, with an undo log.

    Build it once from a scenario; mutate it only through `move_module`, `add_lock`,
    `remove_lock` and `set_pose` so that `undo_to` can restore any earlier `mark()`.
    """

    def __init__(
        self,
        specs: Mapping[str, ModuleSpec],
        placements: Mapping[str, tuple[Cell, int]],
        locks: list[tuple[Port, Port]],
        anchor: str,
        pose: ServicerPose,
        edge: float = 0.40,
    ) -> None:
        self.edge = edge
        self.pose = pose
        self._place_all(specs, placements)
        self._lock_all(anchor, locks)
        self._log = []
        self._build_support_tree()

    def gripper_cell(self) -> Cell | None:
        """The cell the gripper occupies: in front of the grasped face, or None if empty."""
        m = self.taken()
        if m is None:
            return None
        return neighbour(self.cell_of[m], self.world_dir(m, self.grasped_face() or 0))

    def set_pose(self, pose: ServicerPose) -> None:
        """Move the servicer (the position_servicer effect); logged."""
        self._log.append((WorldState._put_pose, self.pose))
        self.pose = pose

    def _put_pose(self, pose: ServicerPose) -> None:
        self.pose = pose
