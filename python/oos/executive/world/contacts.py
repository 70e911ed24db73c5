"""What touches what: the faces of neighbouring modules, interfaces and payloads.

The checks the operators and methods ask before a pick or a place (paper section 6.2):
which neighbours' interface faces meet a module's, which payloads face a cell, how many
neighbour cells are empty. They read `around`, so a caller that asks several about one
cell reads its six neighbours once.
"""

from __future__ import annotations

from oos.executive.world.geometry import (
    FACE_NAMES,
    Cell,
    Face,
    local_face_of,
    local_faces,
    neighbour,
    world_face,
    world_faces,
)
from oos.executive.world.occupancy import Neighbours, Occupancy
from oos.executive.world.ports import INTERFACE, Port


class Contacts(Occupancy):
    """The contact predicates of WorldState (over its occupancy and the module specs)."""

    def world_dir(self, module: str, local: Face) -> Face:
        """World direction of local face `local` of `module`."""
        return world_face(self.rot_of[module], local)

    def face_toward(self, module: str, world: Face) -> Face:
        """Local face of `module` pointing in world direction `world`."""
        return local_face_of(self.rot_of[module], world)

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
