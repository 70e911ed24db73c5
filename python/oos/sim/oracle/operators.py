"""The five operators of docs/domain.md, preconditions then effects, on the oracle's world.

`apply_step` takes a step in the JSON form of docs/domain.md#files (what `msgspec`
makes of a `msgs.Step`), checks every precondition in the order docs/domain.md lists
them, and applies the effect only when all hold; a refusal leaves the world as it was and
says which rule failed, naming the module, the cell and the face.

Written apart from the executive's operators on purpose: where the executive
keeps a rule implicit (a place that would put a module in front of a payload, an unlock
that would leave a module floating), this module states it as a precondition of its own,
so that the same mistake in both is unlikely.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from oos.msgs.names import WORKER_ARM
from oos.sim.oracle.checks import Joints, Kinematics
from oos.sim.oracle.geometry import (
    DIRECTIONS,
    FACES,
    TOOL,
    Port,
    Vec,
    add,
    canonical_rpy,
    neg,
    rotation,
    turn,
)
from oos.sim.oracle.world import World

NEED_EMPTY = 3
"""Empty neighbour cells a module needs to be picked, and a target cell to be placed in."""


@dataclass(frozen=True)
class Verdict:
    """How one step went: applied (`reason` None, with the joints the reach found), or
    refused with the precondition that failed."""

    reason: str | None = None
    joints: Joints = ()

    @property
    def ok(self) -> bool:
        """True when the step was applied."""
        return self.reason is None


def apply_step(world: World, step: dict[str, Any], kin: Kinematics | None = None) -> Verdict:
    """Applies `step` to `world` if every precondition holds, else refuses it (the world
    unchanged). `kin` None: the symbolic rules only (every face reachable, no body)."""
    op = step.get("op")
    rule = _OPERATORS.get(str(op))
    if rule is None:
        return Verdict(f"unknown op {op!r}")
    try:
        return rule(world, step, kin)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        what = f"missing field {e.args[0]!r}" if isinstance(e, KeyError) else str(e)
        return Verdict(f"{op}: malformed step: {what}")


def position_servicer(w: World, s: dict[str, Any], kin: Kinematics | None) -> Verdict:
    """position_servicer(pose): the servicer body at `pose` occupies no module's cell."""
    p = s["pose"]
    pose = {
        "cell": [int(x) for x in p["cell"]],
        "offset": [int(x) for x in p.get("offset", (0, 0, 0))],
        "orientation": int(p.get("orientation", 0)),
    }
    if kin is not None:
        for c in kin.body_cells(pose):
            if c in w.cells:
                return Verdict(
                    f"position_servicer: the servicer body at {pose} would overlap "
                    f"{w.cells[c]} at {list(c)}"
                )
    w.pose = pose
    return Verdict()


def pick(w: World, s: dict[str, Any], kin: Kinematics | None) -> Verdict:
    """pick(arm, module, face): in docs/domain.md's order, the arm is the worker and holds
    nothing, the module is not the anchor, the face is an interface with an empty front,
    three of the module's neighbour cells are empty, and the face is reachable."""
    arm, m, f = str(s["arm"]), str(s["module"]), str(s["face"])
    what = f"pick({arm}, {m}, {f})"
    if arm != WORKER_ARM:
        return Verdict(f"{what}: unknown arm {arm!r}")
    if m not in w.at or f not in FACES:
        return Verdict(f"{what}: no module {m!r}" if m not in w.at else f"{what}: no face {f!r}")
    if w.grasp is not None:
        return Verdict(f"{what}: the arm already holds {w.grasp[0]} (by face {w.grasp[1]})")
    if m == w.anchor:
        return Verdict(f"{what}: {m} is the anchor")
    if not w.interface(m, f):
        return Verdict(f"{what}: face {f} of {m} is payload {w.payload[m][f]!r}, not an interface")
    cell, d = w.at[m], w.world(m, f)
    front = add(cell, d)
    if front in w.cells:
        return Verdict(f"{what}: {w.cells[front]} at {list(front)} is in front of face {f} of {m}")
    free = w.empty_around(cell, None)
    if free < NEED_EMPTY:
        return Verdict(
            f"{what}: {m} at {list(cell)} is not accessible: {free} empty neighbour cells, "
            f"need {NEED_EMPTY}"
        )
    joints = _reach(w, kin, cell, d, None)
    if isinstance(joints, str):
        return Verdict(f"{what}: face {f} of {m} at {list(cell)}: {joints}")
    w.grasp = (m, f)
    w.locks.add(frozenset({TOOL, (m, f)}))
    return Verdict(joints=joints)


def place(w: World, s: dict[str, Any], kin: Kinematics | None) -> Verdict:
    """place(arm, module, cell, orientation): in docs/domain.md's order, the worker holds
    the module, which has no lock left but the gripper's; the cell is empty (or its own)
    with three empty neighbours; the gripper cell at the target is empty; no neighbour's
    payload faces the cell and none of the module's payloads would face a module; the
    grasped face is reachable at the target; the servicer body stays clear of it."""
    arm, m = str(s["arm"]), str(s["module"])
    cell: Vec = (int(s["cell"][0]), int(s["cell"][1]), int(s["cell"][2]))
    rot = rotation(s["orientation"])
    what = f"place({arm}, {m}, {list(cell)}, {list(canonical_rpy(rot))})"
    if arm != WORKER_ARM or w.grasp is None or w.grasp[0] != m:
        held = "nothing" if w.grasp is None else w.grasp[0]
        return Verdict(f"{what}: the arm does not hold {m} (it holds {held})")
    for lock in sorted(sorted(lk) for lk in w.locks if TOOL not in lk):
        if lock[0][0] == m or lock[1][0] == m:
            a, b = lock
            return Verdict(f"{what}: {m} is still locked: {a[0]} {a[1]} / {b[0]} {b[1]}")
    other = w.cells.get(cell, m)
    if other != m:
        return Verdict(f"{what}: cell {list(cell)} is occupied by {other}")
    free = w.empty_around(cell, m)
    if free < NEED_EMPTY:
        return Verdict(
            f"{what}: cell {list(cell)} has {free} empty neighbour cells, need {NEED_EMPTY}"
        )
    face = w.grasp[1]
    grip = turn(rot, FACES[face])
    gcell = add(cell, grip)
    if w.cells.get(gcell, m) != m:
        return Verdict(f"{what}: {w.cells[gcell]} at {list(gcell)} is where the gripper would be")
    why = _payload_problem(w, m, cell, rot)
    if why is not None:
        return Verdict(f"{what}: {why}")
    joints = _reach(w, kin, cell, grip, m)
    if isinstance(joints, str):
        return Verdict(f"{what}: face {face} of {m} at the target: {joints}")
    if kin is not None and cell in kin.body_cells(w.pose):
        return Verdict(f"{what}: {m} at {list(cell)} would overlap the servicer body")
    del w.cells[w.at[m]]
    w.at[m], w.rot[m], w.cells[cell] = cell, rot, m
    return Verdict(joints=joints)


def _payload_problem(w: World, m: str, cell: Vec, rot: Any) -> str | None:
    for d in DIRECTIONS:
        n = add(cell, d)
        o = w.cells.get(n)
        if o is None or o == m:
            continue
        for g, kind in sorted(w.payload[o].items()):
            if w.world(o, g) == neg(d):
                return f"cell {list(cell)} must stay empty: payload {kind!r} of {o} {g} faces it"
    for g, kind in sorted(w.payload[m].items()):
        front = add(cell, turn(rot, FACES[g]))
        o = w.cells.get(front)
        if o is not None and o != m:
            return f"payload {kind!r} of {m} {g} would face {o} at {list(front)}"
    return None


def lock(w: World, s: dict[str, Any], kin: Kinematics | None) -> Verdict:
    """lock(a, b): neither port is the gripper, neither is locked yet, and the two faces
    are touching interfaces."""
    a, b = _port(s["a"]), _port(s["b"])
    what = f"lock({list(a)}, {list(b)})"
    if TOOL in (a, b):
        return Verdict(f"{what}: the gripper closes only by pick")
    for p in (a, b):
        if p[0] not in w.at or p[1] not in FACES:
            return Verdict(f"{what}: no face {p[1]!r} of a module {p[0]!r}")
        other = w.partner(p)
        if other is not None:
            return Verdict(f"{what}: {p[0]} {p[1]} is already locked to {other[0]} {other[1]}")
    if w.touching(*a) != b:
        return Verdict(
            f"{what}: face {a[1]} of {a[0]} at {list(w.at[a[0]])} and face {b[1]} of {b[0]} "
            f"at {list(w.at[b[0]])} are not touching interfaces"
        )
    w.locks.add(frozenset({a, b}))
    return Verdict()


def unlock(w: World, s: dict[str, Any], kin: Kinematics | None) -> Verdict:
    """unlock(a, b): the two ports are locked to each other and opening the lock leaves
    nothing floating; opening the gripper's lock releases the held module."""
    a, b = _port(s["a"]), _port(s["b"])
    what = f"unlock({list(a)}, {list(b)})"
    pair = frozenset({a, b})
    if pair not in w.locks:
        return Verdict(f"{what}: {a[0]} {a[1]} and {b[0]} {b[1]} are not locked to each other")
    w.locks.discard(pair)
    floating = w.floating()
    if floating:
        w.locks.add(pair)
        return Verdict(f"{what}: modules would float: {', '.join(floating)} (nothing holds them)")
    if TOOL in pair:
        w.grasp = None
    return Verdict()


def _port(v: Any) -> Port:
    return (str(v[0]), str(v[1]))


def _reach(w: World, kin: Kinematics | None, cell: Vec, d: Vec, held: str | None) -> Joints | str:
    return () if kin is None else kin.reach(w, cell, d, held)


_OPERATORS: dict[str, Callable[[World, dict[str, Any], Kinematics | None], Verdict]] = {
    "position_servicer": position_servicer,
    "pick": pick,
    "place": place,
    "lock": lock,
    "unlock": unlock,
}
