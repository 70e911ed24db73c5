"""What the goal methods and the move methods share: the symbolic checks of a place, and
the task lists that open a module's locks or release the gripper."""

from __future__ import annotations

from oos.executive.htn import Task
from oos.executive.world.geometry import FACE_NAMES, Cell
from oos.executive.world.state import WORKER_TOOL, Neighbours, WorldState


def unlock_all(state: WorldState, m: str) -> list[Task]:
    """Unlock_m tasks for every module lock of `m`, in local-face order."""
    return [("unlock_m", a, b) for a, b in state.module_locks(m)]


def release(state: WorldState, m: str) -> list[Task]:
    """Lock the held module where it stands and open the gripper."""
    grasped = state.grasped_face()
    pairs = state.touching_interfaces(m)
    return [
        *[("lock_m", a, b) for a, b in pairs],
        ("unlock_m", WORKER_TOOL, (m, FACE_NAMES[grasped or 0])),
    ]


def attachable(state: WorldState, m: str, cell: Cell, rot: int) -> bool:
    """m at (cell, rot) would touch an interface it can lock to."""
    return bool(state.touching_interfaces(m, cell, rot))


def payloads_facing(
    state: WorldState, cell: Cell, m: str, around: Neighbours | None = None
) -> tuple[str, ...]:
    """Modules (other than m) whose payload faces `cell`: they must move first."""
    facing = state.payloads_toward(cell, m, around)
    return tuple([o for o, _ in facing]) if facing else ()


def payload_blockers(state: WorldState, m: str, cell: Cell, rot: int) -> tuple[str, ...]:
    """Modules standing where m's payloads would face once m is at (cell, rot)."""
    blocked = state.payloads_blocked(m, cell, rot)
    return tuple([o for _, o in blocked]) if blocked else ()
