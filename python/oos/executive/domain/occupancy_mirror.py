"""A copy of a world state's occupancy in C++, kept in step with it, for the collision scene.

A confirmation (IK + collision) reads the modules near the arm base from a
kin_core.CellOccupancy; `OccupancyMirror` keeps one in step with a WorldState as its
OccupancyWatcher (every move and undo), copying only the blocks that questions reach.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import chain

import numpy as np

from oos import kin_core
from oos.executive.world.geometry import Cell, Face, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WorldState, block_of

Question = tuple[ServicerPose, Cell, Face, str | None]
"""A confirmation asked: pose, target cell and face, held module."""

COPY_WHOLE_BLOCKS = 27
"""Clients that lie in at most this many blocks (`world.occupancy.BLOCK` cells on a side;
27 = 3 x 3 x 3, about what one question's reach spans) are copied whole at the first
question, in one call; others block by block, as questions reach them. A plan on a
1000-module random client (about 13 blocks) reads nearly every block anyway: copied whole,
one plan of n1000-k7-s10159 took 19.7 M instructions instead of 21.4 M. A plan on the
1000-module stack (125 blocks) reads a few near its top: copied whole, it took 11.6 M
instead of 9.8 M."""


class OccupancyMirror:
    """A kin_core.CellOccupancy kept in step with one WorldState (its OccupancyWatcher).

    A large client is copied only where questions reach: the first question about a base
    cell copies the state's blocks within `reach` cells of it, and from then on every change
    in a copied block is passed on, so the copy costs what the plan looks at, not the size
    of the client; once every block is copied, every change is. Payloads are direction
    bits.

    It also keeps the answers given about this occupancy (`confirmed`, `fits`,
    `tool_blocked`) until the next change: a plan asks the same question twice in a row (Get
    Servicer Position confirms a pose, then the operator on it asks for its joints)."""

    def __init__(self, state: WorldState, reach: int) -> None:
        self.state = state
        self.occupancy = kin_core.CellOccupancy()
        self._reach = reach
        self._blocks: set[Cell] = set()  # copied
        self._bases: set[Cell] = set()  # base cells whose surroundings are copied
        self._boxes: set[tuple[Cell, Cell]] = set()  # boxes of base cells (`around`) likewise
        self._whole = len(state.blocks) <= COPY_WHOLE_BLOCKS
        # A client copied whole has its modules numbered at once, in name order (a dict made
        # in C); one copied block by block numbers them as first seen (a large client of
        # which a plan reads a corner need not number them all).
        self._numbered = self._whole
        self.ids: dict[str, int] = (
            dict(zip(state.specs, range(len(state.specs)), strict=True)) if self._whole else {}
        )
        self._payload_modules = frozenset(state.payload_modules)
        self.confirmed: dict[Question, tuple[float, ...] | None] = {}
        self.fits: dict[ServicerPose, bool] = {}
        self.tool_blocked: dict[tuple[Cell, Face, str | None], bool] = {}
        if self._whole:
            self._copy(state.occupant)

    def id(self, module: str) -> int:
        """The module's number in the copy."""
        return self.ids.setdefault(module, len(self.ids))

    def near(self, base: Cell) -> kin_core.CellOccupancy:
        """The copy, with every cell within `reach` of `base` (on each axis) in it."""
        if not self._whole and base not in self._bases:
            self._copy_blocks(base, base)
            self._bases.add(base)
        return self.occupancy

    def around(self, lo: Cell, hi: Cell) -> kin_core.CellOccupancy:
        """The copy, with every cell within `reach` (on each axis) of a base cell in the box
        `lo`..`hi` in it: what a batch of questions about those base cells reads (the body
        checks of a whole workspace answer)."""
        if not self._whole and (lo, hi) not in self._boxes:
            self._copy_blocks(lo, hi)
            self._boxes.add((lo, hi))
        return self.occupancy

    def _copy_blocks(self, lo: Cell, hi: Cell) -> None:
        """Copies the state's blocks within `reach` of the box `lo`..`hi` not copied yet."""
        n = self._reach
        blo = block_of((lo[0] - n, lo[1] - n, lo[2] - n))
        bhi = block_of((hi[0] + n, hi[1] + n, hi[2] + n))
        for bx in range(blo[0], bhi[0] + 1):
            for by in range(blo[1], bhi[1] + 1):
                for bz in range(blo[2], bhi[2] + 1):
                    if (bx, by, bz) not in self._blocks:
                        self._blocks.add((bx, by, bz))
                        self._copy(self.state.blocks.get((bx, by, bz), {}))
        # With every block copied, the copy is whole: no question needs a look at blocks.
        self._whole = self._blocks.issuperset(self.state.blocks)

    def _forget(self) -> None:
        self.confirmed.clear()
        self.fits.clear()
        self.tool_blocked.clear()

    def _copy(self, members: dict[Cell, str]) -> None:
        """Copies the modules of one block of the state (cell -> module).

        Built from C-level iterations over the block, with the payload bits of the few
        modules that have a payload face set by a second call: a Python loop over every
        module was a quarter of a plan's time (cProfile) on a 1000-module client."""
        if not members:
            return
        n = len(members)
        modules = members.values()
        self.occupancy.occupy_all(
            np.fromiter(chain.from_iterable(members), np.int32, 3 * n).reshape(n, 3),
            np.fromiter(
                map(self.ids.__getitem__ if self._numbered else self.id, modules), np.int32, n
            ),
            np.zeros(n, np.uint32),
        )
        with_payload = sorted(self._payload_modules.intersection(modules))
        if with_payload:
            specs, rot_of, cell_of = self.state.specs, self.state.rot_of, self.state.cell_of
            self.occupancy.occupy_all(
                np.array([cell_of[m] for m in with_payload], np.int32),
                np.array([self.ids[m] for m in with_payload], np.int32),
                np.array(
                    [payload_bits(specs[m].faces, rot_of[m]) for m in with_payload], np.uint32
                ),
            )

    def occupy(self, cell: Cell, module: str, rot: int) -> None:
        self._forget()
        if self._whole or block_of(cell) in self._blocks:
            bits = payload_bits(self.state.specs[module].faces, rot)
            self.occupancy.occupy(cell, self.id(module), bits)

    def vacate(self, cell: Cell) -> None:
        self._forget()
        if self._whole or block_of(cell) in self._blocks:
            self.occupancy.vacate(cell)


@lru_cache(maxsize=4096)
def payload_bits(faces: tuple[str, ...], rot: int) -> int:
    """Bit w set for each world direction w that a payload face of a module with face kinds
    `faces` and rotation `rot` points in: all the scene needs of a module's faces."""
    return sum(1 << world_face(rot, local) for local, kind in enumerate(faces) if kind != INTERFACE)
