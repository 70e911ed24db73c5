"""The three invariants of docs/domain.md, recomputed from scratch on the oracle's world.

Checked after every step the oracle applies (the stub audits with them, the plan
validators refuse a plan that breaks one). A step the operators accept should never break
one; an invariant that fails anyway means a precondition is missing here, so each finding
names the invariant and what breaks it.
"""

from __future__ import annotations

from collections.abc import Sequence

from oos.sim.oracle.geometry import TOOL, Vec, add
from oos.sim.oracle.world import World


def invariant_errors(w: World, body: Sequence[Vec] | None = None) -> list[str]:
    """Every invariant violation of `w`, one sentence each (empty: all hold). `body`: the
    cells the servicer body occupies, if known."""
    out = []
    if len(w.cells) != len(w.at):
        out.append("invariant 1: two modules share a cell")
    for front, (m, f) in w.payload_fronts().items():
        if front in w.cells:
            out.append(
                f"invariant 1: {w.cells[front]} at {list(front)} is in front of payload "
                f"{w.payload[m][f]!r} of {m} {f}"
            )
    if w.grasp is not None:
        g = add(w.at[w.grasp[0]], w.world(*w.grasp))
        if g in w.cells:
            out.append(f"invariant 1: {w.cells[g]} at {list(g)} is in the gripper cell")
    for c in body or ():
        if c in w.cells:
            out.append(f"invariant 1: {w.cells[c]} at {list(c)} overlaps the servicer body")
    fl = w.floating()
    if fl:
        out.append(f"invariant 2: {', '.join(fl)} float (not connected to the servicer)")
    for lock in sorted(sorted(lk) for lk in w.locks):
        a, b = lock
        if TOOL in (a, b):
            held = b if a == TOOL else a
            if held[0] not in w.at or not w.interface(*held):
                out.append(f"invariant 3: the gripper holds {held[0]} {held[1]}, not an interface")
        elif a[0] not in w.at or b[0] not in w.at or w.touching(*a) != b:
            out.append(
                f"invariant 3: lock {a[0]} {a[1]} / {b[0]} {b[1]} joins faces that do not touch"
            )
    return out
