"""The oracle's world and steps <-> the wire messages of oos.msgs.

A `msgs.Step` becomes the JSON form of docs/domain.md#files (what the operators read); the
world goes out as a `msgs.WorldSnapshot` (modules in id order, orientations in canonical
form, locks as sorted port pairs in sorted order: the same bytes the executive sends for
the same world) and comes back from one (a restart of the arm node).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import msgspec

from oos import msgs
from oos.msgs.names import FACES as FACE_NAMES
from oos.sim.oracle.geometry import TOOL, canonical_rpy, cell_of, rotation
from oos.sim.oracle.world import World


def op_name(step: msgs.Step) -> str:
    """The `op` tag of a wire step (`pick`, `unlock`, ...), read without converting it."""
    tag = step.__struct_config__.tag
    assert isinstance(tag, str)
    return tag


def step_dict(step: msgs.Step) -> dict[str, Any]:
    """A wire step as the JSON form of docs/domain.md#files."""
    out: dict[str, Any] = msgspec.to_builtins(step)
    return out


def world_snapshot(w: World, faults: Sequence[msgs.Fault] = ()) -> msgs.WorldSnapshot:
    """`w` as the wire carries it, with the faults that showed."""
    modules = tuple(
        msgs.ModuleState(
            id=m,
            cell=w.at[m],
            orientation=canonical_rpy(w.rot[m]),
            payload={f: w.payload[m][f] for f in FACE_NAMES if f in w.payload[m]},
        )
        for m in sorted(w.at)
    )
    pairs = sorted(tuple(sorted(lock)) for lock in w.locks)
    pose = w.pose
    return msgs.WorldSnapshot(
        modules=modules,
        locks=tuple((a, b) for a, b in pairs),
        anchor=w.anchor,
        grasped=w.grasp,
        servicer=msgs.ServicerPose(
            cell=cell_of(pose["cell"]),
            offset=cell_of(pose.get("offset", (0, 0, 0))),
            orientation=int(pose.get("orientation", 0)),
        ),
        faults=tuple(faults),
    )


def world_from_snapshot(like: World, snap: msgs.WorldSnapshot) -> World:
    """The world `snap` describes, with the payloads of `like` (module kinds are not on
    the wire's restart path); ValueError when it names other modules than `like`."""
    ids = {m.id for m in snap.modules}
    if ids != set(like.at):
        raise ValueError(f"snapshot modules differ from the world: {sorted(ids ^ set(like.at))}")
    w = like.copy()
    w.at = {m.id: cell_of(m.cell) for m in snap.modules}
    w.rot = {m.id: rotation(list(m.orientation)) for m in snap.modules}
    w.cells = {c: m for m, c in w.at.items()}
    w.anchor = snap.anchor or like.anchor
    w.pose = msgspec.to_builtins(snap.servicer)
    w.locks = {frozenset({(a[0], a[1]), (b[0], b[1])}) for a, b in snap.locks}
    w.grasp = None
    for lock in w.locks:
        if TOOL in lock:
            (held,) = lock - {TOOL}
            w.grasp = held
    if snap.grasped is not None and w.grasp is None:
        w.grasp = (snap.grasped[0], snap.grasped[1])
        w.locks.add(frozenset({TOOL, w.grasp}))
    return w
