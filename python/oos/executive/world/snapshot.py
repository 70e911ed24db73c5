"""World state <-> the wire's `msgs.WorldSnapshot` (telemetry, the arm's ground truth).

One place for the conversion, used by the executive (world telemetry, reconciling with what
the arm reports after a link loss) and by the arm stub (answering `state`).
"""

from __future__ import annotations

from collections.abc import Sequence

from oos import msgs
from oos.executive.world.geometry import FACE_NAMES, as_cell, rot_from_rpy, rpy_of
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WORKER_TOOL, Port, WorldState


def pose_message(pose: ServicerPose) -> msgs.ServicerPose:
    """A servicer pose on the wire."""
    return msgs.ServicerPose(cell=pose.cell, offset=pose.offset, orientation=pose.orientation)


def pose_from_message(pose: msgs.ServicerPose) -> ServicerPose:
    """A servicer pose from the wire (ValueError when out of range)."""
    return ServicerPose(
        cell=as_cell(pose.cell), offset=as_cell(pose.offset), orientation=pose.orientation
    )


def locks_of(state: WorldState) -> list[tuple[Port, Port]]:
    """Every lock once, as sorted port pairs, in sorted order."""
    pairs = {tuple(sorted((a, b))) for a, b in state.partner.items()}
    return sorted(pairs)  # type: ignore[arg-type]


def world_snapshot(state: WorldState, faults: Sequence[msgs.Fault] = ()) -> msgs.WorldSnapshot:
    """The state as the wire carries it (modules in id order, locks sorted)."""
    modules = []
    for m in sorted(state.specs):
        spec = state.specs[m]
        payload = {FACE_NAMES[f]: k for f, k in enumerate(spec.faces) if k != INTERFACE}
        modules.append(
            msgs.ModuleState(
                id=m, cell=state.cell_of[m], orientation=rpy_of(state.rot_of[m]), payload=payload
            )
        )
    grasped = state.partner.get(WORKER_TOOL)
    return msgs.WorldSnapshot(
        modules=tuple(modules),
        locks=tuple((a, b) for a, b in locks_of(state)),
        anchor=state.anchor,
        grasped=grasped,
        servicer=pose_message(state.pose),
        faults=tuple(faults),
    )


def differences(state: WorldState, snap: msgs.WorldSnapshot) -> list[str]:
    """What differs between the model and a snapshot, one sentence each (empty: agree)."""
    out = []
    ids = {m.id for m in snap.modules}
    if ids != set(state.specs):
        out.append(f"module sets differ: {sorted(ids ^ set(state.specs))}")
        return out
    for m in snap.modules:
        if (
            tuple(m.cell) != state.cell_of[m.id]
            or rot_from_rpy(list(m.orientation)) != state.rot_of[m.id]
        ):
            out.append(
                f"{m.id} is at {list(m.cell)} {list(m.orientation)}, model says "
                f"{list(state.cell_of[m.id])} {list(rpy_of(state.rot_of[m.id]))}"
            )
    theirs = sorted(tuple(sorted((tuple(a), tuple(b)))) for a, b in snap.locks)
    if theirs != locks_of(state):
        out.append("locks differ")
    if pose_from_message(snap.servicer) != state.pose:
        out.append(f"servicer is at {snap.servicer}, model says {state.pose.to_json()}")
    return out


def state_from_snapshot(like: WorldState, snap: msgs.WorldSnapshot) -> WorldState:
    """A fresh world state holding what the snapshot says is there, with the module kinds
    (faces) of `like`: how the executive takes on the arm's ground truth after a link loss.
    Raises ValueError when the snapshot names other modules than `like` has."""
    ids = {m.id for m in snap.modules}
    if ids != set(like.specs):
        raise ValueError(f"snapshot modules differ from the model: {sorted(ids ^ set(like.specs))}")
    placements = {m.id: (as_cell(m.cell), rot_from_rpy(list(m.orientation))) for m in snap.modules}
    locks = [((a[0], a[1]), (b[0], b[1])) for a, b in snap.locks]
    if snap.grasped is not None and all(WORKER_TOOL not in pair for pair in locks):
        locks.append((WORKER_TOOL, (snap.grasped[0], snap.grasped[1])))
    state = WorldState(
        like.specs,
        placements,
        locks,
        snap.anchor or like.anchor,
        pose_from_message(snap.servicer),
        like.edge,
    )
    state.jammed = set(like.jammed)
    return state
