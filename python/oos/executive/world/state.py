"""The mutable world state the planner works on (docs/domain.md, paper section 6.2).

Why it looks like this:
- Occupancy is a dict keyed by cell, so `Occupied` and every precondition are O(1) whatever
  the size of the client; nothing here iterates over all modules except the invariant check.
- Every mutation appends its inverse to an undo log. The HTN engine takes `mark()` before an
  operator and `undo_to(mark)` when it backtracks, so it never copies the world. A record is
  a tuple `(method, *args)`, not a closure: most are never undone, and a tuple costs a
  fraction of a closure to make and to keep.
- "Nothing floats" (invariant 2) is kept with a support tree: a spanning tree of the lock
  graph rooted at the servicer. Removing a lock that is not a tree edge is free; removing a
  tree edge searches only the part hanging below it for another lock to hang from. So an
  unlock costs what hangs from the lock, not the size of the satellite.
- Watchers (`watch`) are told of every change of where modules stand, undos included: the
  kinematics keeps its own copy of the occupancy (in C++) in step that way.

Ports are `(module id, local face name)`; the worker gripper is `WORKER_TOOL`. Lock-graph
nodes are module ids plus `SERVICER`; the anchor is joined to `SERVICER` by `ANCHOR_EDGE`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol

from oos.executive.world.geometry import (
    FACE_NAMES,
    Cell,
    Face,
    local_face_of,
    local_faces,
    neighbour,
    ring,
    world_face,
    world_faces,
)
from oos.executive.world.pose import ServicerPose

Port = tuple[str, str]
INTERFACE = "interface"
SERVICER = "servicer"
WORKER_TOOL: Port = ("worker", "tool")
ANCHOR_EDGE = "anchor"
RESERVED_IDS = frozenset({"worker", SERVICER})


@dataclass(frozen=True)
class ModuleSpec:
    """What never changes about a module: its id and the kind of each local face.

    `faces[f]` is `INTERFACE` or a payload name (`camera`, `antenna`, ...) for local face f.
    """

    id: str
    faces: tuple[str, str, str, str, str, str] = (INTERFACE,) * 6

    def is_interface(self, local: Face) -> bool:
        """True if local face `local` can lock and be grasped."""
        return self.faces[local] == INTERFACE

    @cached_property
    def payload_faces(self) -> tuple[Face, ...]:
        """The local faces that carry a payload (most modules have none)."""
        return tuple(f for f, kind in enumerate(self.faces) if kind != INTERFACE)


_Undo = tuple[Any, ...]
"""An undo-log record: `(method, *args)`, undone by `method(state, *args)`."""

Neighbours = tuple[str | None, ...]
"""The module in each of a cell's six neighbour cells (None where empty), in face order."""

BLOCK = 8
"""Edge, in cells, of the coarse blocks `WorldState.blocks` groups occupied cells by."""


def block_of(cell: Cell) -> Cell:
    """The coarse block (of BLOCK^3 cells) that `cell` lies in."""
    return (cell[0] // BLOCK, cell[1] // BLOCK, cell[2] // BLOCK)


class OccupancyWatcher(Protocol):
    """Told of every change of where modules stand, undos included (`WorldState.watch`):
    what keeps a copy of the occupancy elsewhere (the kinematics' scene source) in step."""

    def occupy(self, cell: Cell, module: str, rot: int) -> None: ...
    def vacate(self, cell: Cell) -> None: ...


class WorldState:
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
        self.specs: dict[str, ModuleSpec] = {k: specs[k] for k in sorted(specs)}
        # Modules with a payload face, sorted (specs never change): what payload checks visit.
        self.payload_modules: tuple[str, ...] = tuple(
            m for m, s in self.specs.items() if s.payload_faces
        )
        self._watchers: list[OccupancyWatcher] = []
        self.anchor = anchor
        self.pose = pose
        self.cell_of: dict[str, Cell] = {}
        self.rot_of: dict[str, int] = {}
        self.occupant: dict[Cell, str] = {}
        self._around: dict[Cell, Neighbours] = {}  # around's answers
        # The occupied cells again, by coarse block: what is near a cell is found by looking
        # at a few blocks, not at the whole client.
        self.blocks: dict[Cell, dict[Cell, str]] = {}
        self.home: dict[str, tuple[Cell, int]] = {m: placements[m] for m in self.specs}
        self.moved: dict[str, None] = {}
        for mid in self.specs:
            cell, rot = placements[mid]
            self.cell_of[mid] = cell
            self.rot_of[mid] = rot
            if cell not in self.occupant:
                self._occupy(cell, mid)
        self.partner: dict[Port, Port] = {}
        self._links: dict[str, tuple[str, ...]] = {}  # graph_neighbours' answers
        # Locks the arm reported jammed: they stay closed, and no plan may open them.
        self.jammed: set[frozenset[Port]] = set()
        for a, b in locks:
            self._join(a, b)
        self._log: list[_Undo] = []
        self.parent: dict[str, str] = {}
        self.children: dict[str, dict[str, None]] = {SERVICER: {}}
        self._build_support_tree()

    # ----------------------------------------------------------------- predicates (paper 6.2)
    def occupied(self, cell: Cell) -> str | None:
        """Occupied: the module in `cell`, or None."""
        return self.occupant.get(cell)

    def at(self, module: str) -> Cell:
        """At: the cell of `module`."""
        return self.cell_of[module]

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

    def world_dir(self, module: str, local: Face) -> Face:
        """World direction of local face `local` of `module`."""
        return world_face(self.rot_of[module], local)

    def face_toward(self, module: str, world: Face) -> Face:
        """Local face of `module` pointing in world direction `world`."""
        return local_face_of(self.rot_of[module], world)

    def gripper_cell(self) -> Cell | None:
        """The cell the gripper occupies: in front of the grasped face, or None if empty."""
        m = self.taken()
        if m is None:
            return None
        return neighbour(self.cell_of[m], self.world_dir(m, self.grasped_face() or 0))

    def around(self, cell: Cell) -> Neighbours:
        """The module in each of the six neighbour cells of `cell` (None where empty), in
        face order: what the checks below read, for a caller that asks several of them.

        Kept per cell until a neighbour cell's occupant changes (`_occupy`/`_vacate` drop
        it): a plan asks about the same cells again and again between two moves (four
        times in five, in the paper's stacks)."""
        got = self._around.get(cell)
        if got is None:
            get = self.occupant.get
            r = ring(cell)  # (written out: a comprehension costs a frame, and this runs hot)
            got = self._around[cell] = (
                get(r[0]), get(r[1]), get(r[2]), get(r[3]), get(r[4]), get(r[5])
            )  # fmt: skip
        return got

    def empty_neighbours(
        self, cell: Cell, ignore: str | None = None, around: Neighbours | None = None
    ) -> int:
        """How many of the six neighbour cells hold no module (`ignore` counts as absent;
        `around`: `self.around(cell)`, if the caller has it)."""
        n = 0
        for o in self.around(cell) if around is None else around:
            if o is None or o == ignore:
                n += 1
        return n

    def payloads_toward(
        self, cell: Cell, ignore: str | None = None, around: Neighbours | None = None
    ) -> list[tuple[str, Face]]:
        """(neighbour, its local face) for each neighbour of `cell` but `ignore` whose
        payload faces `cell`, in face order (`around`: `self.around(cell)`, if the caller
        has it)."""
        out: list[tuple[str, Face]] = []
        if not self.payload_modules:  # (most clients: no payload anywhere)
            return out
        for f, o in enumerate(self.around(cell) if around is None else around):
            if o is None or o == ignore or not self.specs[o].payload_faces:
                continue
            local = local_faces(self.rot_of[o])[f ^ 1]
            if self.specs[o].faces[local] != INTERFACE:
                out.append((o, local))
        return out

    def payloads_blocked(
        self, module: str, cell: Cell, rot: int, around: Neighbours | None = None
    ) -> list[tuple[Face, str]]:
        """(local face, the module in front of it) for each payload face of `module` that
        would face another module if `module` stood at `cell` with rotation `rot`, in
        local-face order (`around`: `self.around(cell)`, if the caller has it)."""
        out: list[tuple[Face, str]] = []
        payloads = self.specs[module].payload_faces
        if not payloads:
            return out
        if around is None:
            around = self.around(cell)
        for local in payloads:
            front = around[world_face(rot, local)]
            if front is not None and front != module:
                out.append((local, front))
        return out

    def payload_facing(
        self, cell: Cell, ignore: str | None = None, around: Neighbours | None = None
    ) -> str | None:
        """Why `cell` must stay empty because a neighbour's payload faces it, or None."""
        facing = self.payloads_toward(cell, ignore, around)
        if not facing:
            return None
        o, local = facing[0]
        return f"payload {self.specs[o].faces[local]!r} of {o} (face {FACE_NAMES[local]}) faces it"

    def touching_interfaces(
        self,
        module: str,
        cell: Cell | None = None,
        rot: int | None = None,
        around: Neighbours | None = None,
    ) -> list[tuple[Port, Port]]:
        """Pairs (own port, neighbour port) of touching interface faces, in local-face order.

        With `cell`/`rot` given, for `module` as if it stood there (used to plan a place);
        `around`: `self.around(cell)`, if the caller has it.
        """
        cell = self.cell_of[module] if cell is None else cell
        rot = self.rot_of[module] if rot is None else rot
        faces = self.specs[module].faces
        if around is None:
            around = self.around(cell)
        out: list[tuple[Port, Port]] = []
        for local, w in enumerate(world_faces(rot)):
            o = around[w]
            if o is None or o == module or faces[local] != INTERFACE:
                continue
            theirs = local_faces(self.rot_of[o])[w ^ 1]
            if self.specs[o].faces[theirs] == INTERFACE:
                out.append(((module, FACE_NAMES[local]), (o, FACE_NAMES[theirs])))
        return out

    def touching(self, a: Port, b: Port) -> bool:
        """Ports `a` and `b` are interface faces of neighbours that face each other: the pair
        is one of `touching_interfaces(a[0])`, checked without listing them all (a port
        with an unknown face name, or two ports of one module, touch nothing)."""
        ma, mb = a[0], b[0]
        if a[1] not in FACE_NAMES or b[1] not in FACE_NAMES or ma == mb:
            return False
        fa, fb = FACE_NAMES.index(a[1]), FACE_NAMES.index(b[1])
        w = world_face(self.rot_of[ma], fa)
        return (
            self.occupant.get(neighbour(self.cell_of[ma], w)) == mb
            and world_face(self.rot_of[mb], fb) == w ^ 1
            and self.specs[ma].faces[fa] == INTERFACE
            and self.specs[mb].faces[fb] == INTERFACE
        )

    def module_locks(self, module: str) -> list[tuple[Port, Port]]:
        """Module-module locks of `module` (not the gripper), in local-face order."""
        out = []
        for name in FACE_NAMES:
            p = self.partner.get((module, name))
            if p is not None and p != WORKER_TOOL:
                out.append(((module, name), p))
        return out

    # ------------------------------------------------------------------- lock graph (inv. 2)
    def node_of(self, port: Port) -> str:
        """Lock-graph node of a port: the module, or SERVICER for the gripper."""
        return SERVICER if port == WORKER_TOOL else port[0]

    def graph_neighbours(self, node: str) -> tuple[str, ...]:
        """Nodes joined to `node` by a lock, the anchor edge or the grasp, in fixed order
        (kept until a lock of `node` changes: the support-tree searches ask again and
        again)."""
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
                out.append(SERVICER if p == WORKER_TOOL else p[0])  # (node_of, written out)
        return tuple(out)

    def _build_support_tree(self) -> None:
        """Breadth-first spanning tree from SERVICER; floating modules stay outside it."""
        frontier = [SERVICER]
        while frontier:
            nxt: list[str] = []
            for u in frontier:
                for v in self.graph_neighbours(u):
                    if v != SERVICER and v not in self.parent:
                        self.parent[v] = u
                        self.children.setdefault(u, {})[v] = None
                        self.children.setdefault(v, {})
                        nxt.append(v)
            frontier = nxt

    def _subtree(self, root: str) -> list[str]:
        out = [root]
        i = 0
        while i < len(out):
            out.extend(self.children.get(out[i], {}))
            i += 1
        return out

    def _set_parent(self, node: str, new: str) -> None:
        old = self.parent[node]
        self._hang(node, old, new)
        self._log.append((WorldState._hang, node, new, old))

    def _hang(self, node: str, old: str, new: str) -> None:
        """Move `node` in the support tree from under `old` to under `new`."""
        del self.children[old][node]
        self.children.setdefault(new, {})[node] = None
        self.parent[node] = new

    def has_dependents(self, module: str) -> bool:
        """`bool(dependents(module))`."""
        return bool(self.dependents(module))

    def dependents(self, module: str) -> list[str]:
        """Modules that would float if `module` were lifted out with all its locks, sorted.

        Only the part of the support tree below `module` can lose support, so the cost is
        the size of that part.
        """
        if module not in self.parent or not self.children.get(module):
            return []
        below = self._subtree(module)[1:]
        inside = set(below)
        stack = []  # those held from outside the part below, not through `module`
        for x in below:
            for y in self.graph_neighbours(x):
                if y not in inside and y != module:
                    stack.append(x)
                    break
        supported = set(stack)
        while stack:
            x = stack.pop()
            for y in self.graph_neighbours(x):
                if y in inside and y not in supported:
                    supported.add(y)
                    stack.append(y)
        return sorted(inside - supported)

    def carriers(self, module: str, deps: list[str]) -> set[str]:
        """The modules of `deps` (= `dependents(module)`) that have dependents of their own:
        `{d for d in deps if has_dependents(d)}`, in one pass over what hangs from `module`
        instead of one per dependent.

        The dependents lock only to each other and to `module` (a lock to anything else
        would hold them up without it), and anything else stays held up without any one of
        them. So a dependent carries others exactly when taking it out cuts some of them off
        from `module`: the cut vertices of the lock graph on `module` and its dependents,
        which one depth-first search from `module` finds (Hopcroft-Tarjan; two locks
        between the same two modules change nothing).
        """
        members = set(deps)
        members.add(module)
        order = {module: 0}  # discovery order
        low = {module: 0}  # the earliest discovered node each subtree has a lock to
        above: dict[str, str | None] = {module: None}
        out: set[str] = set()
        stack = [(module, iter(self.graph_neighbours(module)))]
        while stack:
            x, links = stack[-1]
            for y in links:
                if y not in members:
                    continue
                if y not in order:
                    order[y] = low[y] = len(order)
                    above[y] = x
                    stack.append((y, iter(self.graph_neighbours(y))))
                    break
                if y != above[x] and order[y] < low[x]:
                    low[x] = order[y]
            else:
                stack.pop()
                p = above[x]
                if p is not None:
                    if low[x] < low[p]:
                        low[p] = low[x]
                    if p != module and low[x] >= order[p]:
                        out.add(p)
        return out

    # ------------------------------------------------------------------------- mutations
    def mark(self) -> int:
        """A point in the undo log to return to with `undo_to`."""
        return len(self._log)

    def undo_to(self, mark: int) -> None:
        """Revert every mutation made after `mark()` returned `mark`, newest first."""
        log = self._log
        while len(log) > mark:
            undo = log.pop()
            undo[0](self, *undo[1:])

    def move_module(self, module: str, cell: Cell, rot: int) -> None:
        """Put `module` at `cell` with rotation `rot` (the place effect); logged.

        `moved` remembers, in order, every module that has moved since the start; `home`
        keeps the start placements, so the planner can put displaced modules back.
        """
        old_cell, old_rot = self.cell_of[module], self.rot_of[module]
        vacated = self.occupant.get(old_cell) == module
        if vacated:
            self._vacate(old_cell)
        self.cell_of[module] = cell
        self.rot_of[module] = rot
        self._occupy(cell, module)
        first_move = module not in self.moved
        self.moved[module] = None
        self._log.append((WorldState._unmove, module, old_cell, old_rot, first_move, vacated))

    def _unmove(
        self, module: str, old_cell: Cell, old_rot: int, first_move: bool, vacated: bool
    ) -> None:
        """Undo `move_module`: `module` back at `old_cell` with `old_rot` (its occupant
        again only if the move vacated it: in a snapshot with two modules in one cell, the
        one listed there stays listed)."""
        if first_move:
            del self.moved[module]
        self._vacate(self.cell_of[module])
        self.cell_of[module] = old_cell
        self.rot_of[module] = old_rot
        if vacated:
            self._occupy(old_cell, module)

    def watch(self, watcher: OccupancyWatcher) -> None:
        """Tell `watcher` of every change from now on. It reads where modules stand now
        from `occupant` (or `blocks`) and `rot_of` itself, in bulk; a watcher that copies
        only some blocks may drop the changes in the others and read them from `blocks`
        when it gets there."""
        self._watchers.append(watcher)

    def unwatch(self, watcher: OccupancyWatcher) -> None:
        """Stop telling `watcher` (one that `watch` was given)."""
        self._watchers.remove(watcher)

    def _occupy(self, cell: Cell, module: str) -> None:
        """`module` (its `rot_of` already set) now stands in `cell`."""
        self.occupant[cell] = module
        self._forget_around(cell)
        self.blocks.setdefault(block_of(cell), {})[cell] = module
        for w in self._watchers:
            w.occupy(cell, module, self.rot_of[module])

    def _vacate(self, cell: Cell) -> None:
        del self.occupant[cell]
        self._forget_around(cell)
        block = block_of(cell)
        members = self.blocks[block]
        del members[cell]
        if not members:
            del self.blocks[block]
        for w in self._watchers:
            w.vacate(cell)

    def _forget_around(self, cell: Cell) -> None:
        """The occupant of `cell` changed: so did `around` of each of its neighbours."""
        drop = self._around.pop
        for c in ring(cell):
            drop(c, None)

    def set_pose(self, pose: ServicerPose) -> None:
        """Move the servicer (the position_servicer effect); logged."""
        self._log.append((WorldState._put_pose, self.pose))
        self.pose = pose

    def _put_pose(self, pose: ServicerPose) -> None:
        self.pose = pose

    def add_lock(self, a: Port, b: Port) -> None:
        """Lock ports `a` and `b` (lock, or the gripper closing in pick); logged.

        A new lock never changes the support tree: both ends are already supported.
        """
        self._join(a, b)
        self._log.append((WorldState._part, a, b))

    def remove_lock(self, a: Port, b: Port) -> bool:
        """Open the lock a-b unless that leaves a module floating; True if it was opened.

        If the lock is a support-tree edge, the part below it is searched for another lock
        (or the grasp, or the anchor edge) to hang from and re-hung there.
        """
        u, v = self.node_of(a), self.node_of(b)
        child = u if self.parent.get(u) == v else v if self.parent.get(v) == u else None
        hang: tuple[list[str], str] | None = None
        if child is not None:
            top = self.parent[child]
            below = self._subtree(child)
            inside = set(below)
            for x in below:
                for y in self.graph_neighbours(x):
                    if y not in inside and not (x == child and y == top):
                        hang = (self._path_up(x, child), y)
                        break
                if hang is not None:
                    break
            if hang is None:
                return False
        self._part(a, b)
        self._log.append((WorldState._join, a, b))
        if hang is not None:
            path, outside = hang
            for i in range(len(path) - 1, 0, -1):
                self._set_parent(path[i], path[i - 1])
            self._set_parent(path[0], outside)
        return True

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
        links.pop(SERVICER if a == WORKER_TOOL else a[0], None)  # (node_of, written out)
        links.pop(SERVICER if b == WORKER_TOOL else b[0], None)

    def _path_up(self, x: str, top: str) -> list[str]:
        path = [x]
        while path[-1] != top:
            path.append(self.parent[path[-1]])
        return path
