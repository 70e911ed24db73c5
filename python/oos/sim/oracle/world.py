"""The world the oracle keeps: cells, rotations, payloads, locks, the grasp, the pose.

Its own bookkeeping, apart from the executive's `WorldState`: rotations are numpy matrices,
a lock is a frozenset of two ports, and support (nothing floats) is a fresh search over the
lock graph whenever it is asked, never an incrementally kept tree.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from oos.sim.oracle.geometry import FACES, TOOL, Port, Vec, add, cell_of, neg, rotation, turn

Lock = frozenset[Port]
RESERVED = frozenset({TOOL[0], "servicer"})
"""Names no module may have: the arm, and the servicer node of the support graph."""


class ScenarioDocError(ValueError):
    """A scenario document the oracle cannot read; the message names entry and field."""


class World:
    """One world of docs/domain.md. `World(doc)` is the start state of a parsed scenario
    document (`where` names it in errors)."""

    def __init__(self, doc: dict[str, Any], where: str = "<scenario>") -> None:
        self.at: dict[str, Vec] = {}
        self.rot: dict[str, np.ndarray] = {}
        self.payload: dict[str, dict[str, str]] = {}
        for i, m in enumerate(_field(doc, "modules", where, "scenario")):
            entry = f"modules[{i}]"
            try:
                mid = str(m["id"])
                if mid in self.at or mid in RESERVED:
                    raise ValueError(f"id: {mid!r} is {'reserved' if mid in RESERVED else 'taken'}")
                self.at[mid] = cell_of(m["cell"])
                self.rot[mid] = rotation(m.get("orientation", [0, 0, 0]))
                self.payload[mid] = {str(f): str(k) for f, k in (m.get("payload") or {}).items()}
            except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
                raise ScenarioDocError(f"{where}: {entry}: {_why(e)}") from None
            if any(f not in FACES for f in self.payload[mid]):
                raise ScenarioDocError(f"{where}: {entry} ({mid}): payload: unknown face")
        self.cells: dict[Vec, str] = {c: m for m, c in self.at.items()}
        self.anchor: str = str(_field(doc, "anchor", where, "scenario"))
        if self.anchor not in self.at:
            raise ScenarioDocError(f"{where}: scenario: anchor: unknown module {self.anchor!r}")
        self.pose: dict[str, Any] = dict(_field(doc, "servicer", where, "scenario"))
        self.grasp: Port | None = None
        self.locks: set[Lock] = set()
        raw = doc.get("locks", "all")
        if raw == "all":
            for m in sorted(self.at):
                for f in FACES:
                    other = self.touching(m, f)
                    if other is not None:
                        self.locks.add(frozenset({(m, f), other}))
        else:
            try:
                for a, b in raw:
                    self.locks.add(frozenset({(str(a[0]), str(a[1])), (str(b[0]), str(b[1]))}))
            except (TypeError, ValueError, IndexError) as e:
                raise ScenarioDocError(f"{where}: scenario: locks: {_why(e)}") from None

    def copy(self) -> World:
        """An independent copy (rotations are shared: nobody changes a matrix in place)."""
        out = copy.copy(self)
        out.at, out.rot, out.cells = dict(self.at), dict(self.rot), dict(self.cells)
        out.pose, out.locks = dict(self.pose), set(self.locks)
        return out

    def world(self, m: str, f: str) -> Vec:
        """The world direction local face `f` of `m` points in."""
        return turn(self.rot[m], FACES[f])

    def interface(self, m: str, f: str) -> bool:
        """Whether face `f` of `m` is an interface (not a payload)."""
        return f not in self.payload[m]

    def touching(self, m: str, f: str) -> Port | None:
        """The interface (module, face) that m's interface face f touches, if any."""
        if not self.interface(m, f):
            return None
        d = self.world(m, f)
        o = self.cells.get(add(self.at[m], d))
        if o is None:
            return None
        for g in FACES:
            if self.world(o, g) == neg(d) and self.interface(o, g):
                return (o, g)
        return None

    def partner(self, port: Port) -> Port | None:
        """The port `port` is locked to, if any."""
        for lock in self.locks:
            if port in lock:
                return next(iter(lock - {port}))
        return None

    def empty_around(self, cell: Vec, ignore: str | None) -> int:
        """How many of `cell`'s six neighbours are empty (`ignore`'s cell counts as empty)."""
        return sum(1 for d in FACES.values() if self.cells.get(add(cell, d), ignore) == ignore)

    def floating(self) -> list[str]:
        """The modules not connected to the servicer through locks (a fresh search; the
        gripper counts as the servicer, and the anchor is joined to it)."""
        adj: dict[str, set[str]] = {"servicer": {self.anchor}, self.anchor: {"servicer"}}
        for lock in self.locks:
            a, b = sorted(lock)
            u = "servicer" if a == TOOL else a[0]
            v = "servicer" if b == TOOL else b[0]
            adj.setdefault(u, set()).add(v)
            adj.setdefault(v, set()).add(u)
        seen, todo = {"servicer"}, ["servicer"]
        while todo:
            for v in adj.get(todo.pop(), set()):
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        return sorted(m for m in self.at if m not in seen)

    def payload_fronts(self) -> dict[Vec, tuple[str, str]]:
        """Every cell in front of a payload face: cell -> (module, face)."""
        return {
            add(self.at[m], self.world(m, f)): (m, f)
            for m in sorted(self.at)
            for f in self.payload[m]
        }


def _field(doc: Any, key: str, where: str, entry: str) -> Any:
    if not isinstance(doc, dict) or key not in doc:
        raise ScenarioDocError(f"{where}: {entry}: {key}: missing")
    return doc[key]


def _why(e: Exception) -> str:
    if isinstance(e, KeyError):
        return f"{e.args[0]}: missing"
    return str(e) or type(e).__name__
