"""The locks: which port is locked to which, and the lock graph they make.

Lock-graph nodes are module ids plus `SERVICER`; the anchor is joined to `SERVICER`, and so
is the module the gripper holds. `graph_neighbours` is what the support tree searches, so
its answers are kept per node until a lock of that node changes.
"""

from __future__ import annotations

from oos.executive.world.geometry import FACE_NAMES, Face
from oos.executive.world.ports import SERVICER, WORKER_TOOL, Port, node_of
from oos.executive.world.undo_log import UndoLog


class LockGraph(UndoLog):
    """The lock part of WorldState: ports locked together, the grasp, the anchor."""

    anchor: str

    def _lock_all(self, anchor: str, locks: list[tuple[Port, Port]]) -> None:
        """The start locks, and the anchor that holds the client to the servicer."""
        self.anchor = anchor
        self.partner: dict[Port, Port] = {}
        self._links: dict[str, tuple[str, ...]] = {}  # graph_neighbours' answers
        # Locks the arm reported jammed: they stay closed, and no plan may open them.
        self.jammed: set[frozenset[Port]] = set()
        for a, b in locks:
            self._join(a, b)

    def taken(self) -> str | None:
        """Taken: the module the worker gripper holds, or None."""
        p = self.partner.get(WORKER_TOOL)
        return None if p is None else p[0]

    def grasped_face(self) -> Face | None:
        """Local face index by which the held module is grasped, or None."""
        p = self.partner.get(WORKER_TOOL)
        return None if p is None else FACE_NAMES.index(p[1])

    def locked(self, a: Port, b: Port) -> bool:
        """Locked(a, b): the two ports are locked together."""
        return self.partner.get(a) == b

    def module_locks(self, module: str) -> list[tuple[Port, Port]]:
        """Module-module locks of `module` (not the gripper), in local-face order."""
        out = []
        for name in FACE_NAMES:
            p = self.partner.get((module, name))
            if p is not None and p != WORKER_TOOL:
                out.append(((module, name), p))
        return out

    def graph_neighbours(self, node: str) -> tuple[str, ...]:
        """Nodes joined to `node` by a lock, the anchor or the grasp, in fixed order (kept
        until a lock of `node` changes: the support-tree searches ask again and again)."""
        got = self._links.get(node)
        if got is None:
            got = self._links[node] = self._lock_neighbours(node)
        return got

    def _lock_neighbours(self, node: str) -> tuple[str, ...]:
        if node == SERVICER:
            held = self.taken()
            return (self.anchor,) if held is None else (self.anchor, held)
        out = [SERVICER] if node == self.anchor else []
        get = self.partner.get
        for name in FACE_NAMES:
            p = get((node, name))
            if p is not None:
                out.append(node_of(p))
        return tuple(out)

    def add_lock(self, a: Port, b: Port) -> None:
        """Lock ports `a` and `b` (lock, or the gripper closing in pick); logged.

        A new lock never changes the support tree: both ends are already supported.
        """
        self._join(a, b)
        self._log.append((LockGraph._part, a, b))

    def _join(self, a: Port, b: Port) -> None:
        """Ports `a` and `b` now locked (every change of the locks goes through here or
        `_part`, which drop the `graph_neighbours` answers of the two nodes it joins)."""
        self.partner[a] = b
        self.partner[b] = a
        self._relinked(a, b)

    def _part(self, a: Port, b: Port) -> None:
        """The lock `a`-`b` now open."""
        del self.partner[a]
        del self.partner[b]
        self._relinked(a, b)

    def _relinked(self, a: Port, b: Port) -> None:
        """The lock a-b changed: only the neighbours of its two nodes did (the gripper's
        node is SERVICER, whose neighbours are the anchor and the held module)."""
        links = self._links
        links.pop(node_of(a), None)
        links.pop(node_of(b), None)
