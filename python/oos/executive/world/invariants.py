"""Invariants 1-3 of docs/domain.md, checked from scratch on a `WorldState`.

This is deliberately independent of the incremental bookkeeping in `WorldState` (support
tree, partner map symmetry): it recomputes everything, costs O(modules), and is meant for
loading, tests and the executive's sanity checks, not for the planner's inner loop.
"""

from __future__ import annotations

from collections.abc import Callable

from oos.executive.world.geometry import FACE_NAMES, neighbour, opposite
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, SERVICER, WORKER_TOOL, Port, WorldState

ServicerFits = Callable[[WorldState, ServicerPose], bool]


def check_invariants(state: WorldState, servicer_fits: ServicerFits | None = None) -> list[str]:
    """Every violated invariant as a readable sentence; empty if the state is legal.

    `servicer_fits` (usually `Kinematics.servicer_fits`) adds the servicer-body part of
    invariant 1; without it that part is not checked.
    """
    out: list[str] = []
    out += _check_cells(state)
    if servicer_fits is not None and not servicer_fits(state, state.pose):
        out.append("invariant 1: the servicer body overlaps a module")
    out += _check_locks(state)
    out += _check_support(state)
    return out


def _check_cells(state: WorldState) -> list[str]:
    out: list[str] = []
    seen: dict[tuple[int, int, int], str] = {}
    for mid in sorted(state.cell_of):
        cell = state.cell_of[mid]
        if cell in seen:
            out.append(f"invariant 1: {seen[cell]} and {mid} share cell {list(cell)}")
        seen[cell] = mid
    for mid in sorted(state.cell_of):
        cell = state.cell_of[mid]
        for local, kind in enumerate(state.specs[mid].faces):
            if kind == INTERFACE:
                continue
            front = neighbour(cell, state.world_dir(mid, local))
            if front in seen:
                out.append(
                    f"invariant 1: {seen[front]} at {list(front)} is in front of payload "
                    f"{kind!r} of {mid} (face {FACE_NAMES[local]})"
                )
    gripper = state.gripper_cell()
    if gripper is not None and gripper in seen:
        out.append(f"invariant 1: {seen[gripper]} at {list(gripper)} is where the gripper is")
    return out


def _check_locks(state: WorldState) -> list[str]:
    out: list[str] = []
    for a in sorted(state.partner):
        b = state.partner[a]
        if state.partner.get(b) != a:
            out.append(f"lock table: {list(a)} -> {list(b)} is not symmetric")
            continue
        if a > b:
            continue
        why = _lock_problem(state, a, b)
        if why:
            out.append(f"invariant 3: lock {list(a)}-{list(b)}: {why}")
    return out


def _lock_problem(state: WorldState, a: Port, b: Port) -> str | None:
    if a == WORKER_TOOL or b == WORKER_TOOL:
        port = b if a == WORKER_TOOL else a
        if port[0] not in state.specs:
            return f"unknown module {port[0]}"
        if state.specs[port[0]].faces[FACE_NAMES.index(port[1])] != INTERFACE:
            return "gripper locked to a payload face"
        return None
    for mid, _ in (a, b):
        if mid not in state.specs:
            return f"unknown module {mid}"
    fa, fb = FACE_NAMES.index(a[1]), FACE_NAMES.index(b[1])
    if state.specs[a[0]].faces[fa] != INTERFACE or state.specs[b[0]].faces[fb] != INTERFACE:
        return "a face is not an interface"
    wa, wb = state.world_dir(a[0], fa), state.world_dir(b[0], fb)
    if wb != opposite(wa) or neighbour(state.cell_of[a[0]], wa) != state.cell_of[b[0]]:
        return "faces do not touch"
    return None


def _check_support(state: WorldState) -> list[str]:
    """Invariant 2 by a fresh breadth-first search from the servicer over the lock graph."""
    adj: dict[str, list[str]] = {SERVICER: [state.anchor]}
    adj.setdefault(state.anchor, []).append(SERVICER)
    for a in sorted(state.partner):
        b = state.partner[a]
        u = SERVICER if a == WORKER_TOOL else a[0]
        v = SERVICER if b == WORKER_TOOL else b[0]
        adj.setdefault(u, []).append(v)
    seen = {SERVICER}
    todo = [SERVICER]
    while todo:
        for v in adj.get(todo.pop(), []):
            if v not in seen:
                seen.add(v)
                todo.append(v)
    floating = sorted(m for m in state.cell_of if m not in seen)
    if floating:
        return [f"invariant 2: modules float (not connected to the servicer): {floating}"]
    return []
