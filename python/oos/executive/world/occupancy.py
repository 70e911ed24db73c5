"""Where modules stand: the cell of each, the occupant of each cell, and who is told.

Occupancy is a dict keyed by cell, so `occupied` and every precondition are O(1) whatever
the size of the client; the occupied cells are grouped again by coarse block (`blocks`), so
what is near a cell is found by looking at a few blocks, not at the whole client. Watchers
(`watch`) are told of every change, undos included: the kinematics keeps its own copy of
the occupancy (in C++) in step that way.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol

from oos.executive.world.geometry import Cell, ring
from oos.executive.world.ports import ModuleSpec
from oos.executive.world.undo_log import UndoLog

Neighbours = tuple[str | None, ...]
"""The module in each of a cell's six neighbour cells (None where empty), in face order."""

BLOCK = 8
"""Edge, in cells, of the coarse blocks `Occupancy.blocks` groups occupied cells by."""


def block_of(cell: Cell) -> Cell:
    """The coarse block (of BLOCK^3 cells) that `cell` lies in."""
    return (cell[0] // BLOCK, cell[1] // BLOCK, cell[2] // BLOCK)


class OccupancyWatcher(Protocol):
    """Told of every change of where modules stand, undos included (`WorldState.watch`):
    what keeps a copy of the occupancy elsewhere (the kinematics' scene source) in step."""

    def occupy(self, cell: Cell, module: str, rot: int) -> None: ...
    def vacate(self, cell: Cell) -> None: ...


class Occupancy(UndoLog):
    """The occupancy part of WorldState: modules, their cells and rotations, one move."""

    def _place_all(
        self, specs: Mapping[str, ModuleSpec], placements: Mapping[str, tuple[Cell, int]]
    ) -> None:
        """Every module at its start placement (the first one listed in a cell stands there:
        a snapshot may list two in one cell)."""
        self.specs: dict[str, ModuleSpec] = {k: specs[k] for k in sorted(specs)}
        # Modules with a payload face, sorted (specs never change): what payload checks visit.
        self.payload_modules: tuple[str, ...] = tuple(
            m for m, s in self.specs.items() if s.payload_faces
        )
        self._watchers: list[OccupancyWatcher] = []
        self.cell_of: dict[str, Cell] = {}
        self.rot_of: dict[str, int] = {}
        self.occupant: dict[Cell, str] = {}
        self._around: dict[Cell, Neighbours] = {}  # around's answers
        self.blocks: dict[Cell, dict[Cell, str]] = {}
        self.home: dict[str, tuple[Cell, int]] = {m: placements[m] for m in self.specs}
        self.moved: dict[str, None] = {}
        for mid in self.specs:
            cell, rot = placements[mid]
            self.cell_of[mid] = cell
            self.rot_of[mid] = rot
            if cell not in self.occupant:
                self._occupy(cell, mid)

    def occupied(self, cell: Cell) -> str | None:
        """Occupied: the module in `cell`, or None."""
        return self.occupant.get(cell)

    def at(self, module: str) -> Cell:
        """At: the cell of `module`."""
        return self.cell_of[module]

    def around(self, cell: Cell) -> Neighbours:
        """The module in each of the six neighbour cells of `cell` (None where empty), in
        face order: what the contact checks read, for a caller that asks several of them.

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
        self._log.append((Occupancy._unmove, module, old_cell, old_rot, first_move, vacated))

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
