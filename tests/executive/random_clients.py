"""Random connected clients, and goals reached from them by random legal moves: the one
generator behind the property tests (hypothesis draws) and bench/random_tasks.py (a
seeded `random.Random`).

A client is a polycube grown from the anchor M0 at [0, 0, 0]: each module is added at a
random empty cell next to the modules so far (within `layers` layers, z = 0 ..
layers - 1, if bounded), turned by one of six grid rotations. Spare modules S0, S1, ...
are then docked at random empty cells next to the client (any side, outside the layers
too). Each module then carries, with probability 1 / `payload_one_in`, one payload face on
a face with an empty front. Every touching interface pair is locked (`locks: all`), so the
client is connected. The servicer starts above the client (two cells over its highest
module, arm pointing down).

Goals come from a random walk of whole-module moves from the start, each legal by the
rules of docs/domain.md as the independent validator (`oos.sim.oracle.World`) models
them, never by the planner's code: the module is not the anchor, has three empty
neighbours and a free interface face to grasp, nothing hangs from it (opening its locks
with the gripper closed leaves nothing floating); the target is empty, has three empty
neighbours, is in front of no payload, leaves the module's own payloads free, gives the
module an interface to lock to and keeps the grasped face's front free. The module keeps
its orientation. The goals are the final cells of the modules the walk moved, in random
order, so a symbolic plan exists: `walk_steps` writes the walk itself as plan steps, which
`validate_plan` accepts. A caller may also pass an `admit` hook that every move must pass
(bench/arm_witness.py's `ArmWalk` admits only moves the real arm can make).

Randomness comes only through a `Chooser`, so one generator serves hypothesis (which can
shrink its draws) and a seeded run alike; the same chooser state gives the same task.
"""

from __future__ import annotations

import bisect
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, TypeVar

from oos.sim.oracle import FACES, TOOL, Vec, World, add

T = TypeVar("T")

ROTS: list[list[int]] = [[0, 0, 0], [0, 0, 90], [0, 90, 0], [90, 0, 0], [0, 0, 180], [90, 90, 0]]
"""The orientations (roll, pitch, yaw in degrees) a module is drawn with."""
DIRS: list[Vec] = list(FACES.values())
SERVICER_ABOVE = 2
"""Cells between the client's highest module and the servicer's start cell."""
SERVICER_DOWN = 4
"""The start pose's orientation: the arm base turned 180 degrees, the arm pointing down."""


class Chooser(Protocol):
    """Where the generator's randomness comes from."""

    def integer(self, lo: int, hi: int) -> int:
        """An integer in lo..hi, both included."""
        ...

    def choice(self, options: Sequence[T]) -> T:
        """One of `options` (not empty)."""
        ...

    def permutation(self, items: Sequence[T]) -> list[T]:
        """`items` in a random order."""
        ...


class SeededChooser:
    """A `Chooser` over `random.Random(seed)`: the same seed gives the same draws."""

    def __init__(self, seed: int | str) -> None:
        self.rng = random.Random(seed)

    def integer(self, lo: int, hi: int) -> int:
        return self.rng.randint(lo, hi)

    def choice(self, options: Sequence[T]) -> T:
        return options[self.rng.randrange(len(options))]

    def permutation(self, items: Sequence[T]) -> list[T]:
        return self.rng.sample(list(items), len(items))


@dataclass(frozen=True)
class ClientSpec:
    """The shape of a random client: `modules` in the polycube (anchor included), grown
    within `layers` layers (None: unbounded), then `spares` docked on it; a module has a
    payload face with probability 1 / `payload_one_in`."""

    modules: int
    layers: int | None = 5
    spares: int = 0
    payload_one_in: int = 12


class Move(NamedTuple):
    """One whole-module move of a walk: `module` to `cell`, grasped by local `face`."""

    module: str
    cell: Vec
    face: str


@dataclass
class RandomTask:
    """A scenario document with goals, and the walk of legal moves that reaches them."""

    doc: dict[str, Any]
    walk: list[Move]


def grow_client(ch: Chooser, spec: ClientSpec, name: str = "random") -> dict[str, Any]:
    """A scenario document (no goals yet) of a random client of `spec` (module doc)."""
    if spec.modules < 1:
        raise ValueError(f"a client needs at least one module, got {spec.modules}")
    cells = _polycube(ch, spec.modules, spec.layers)
    ids = [f"M{i}" for i in range(len(cells))]
    taken = set(cells)
    for i in range(spec.spares):
        surface = sorted({add(c, d) for c in cells for d in DIRS} - taken)
        c = ch.choice(surface)
        cells.append(c)
        taken.add(c)
        ids.append(f"S{i}")
    modules: list[dict[str, Any]] = [
        {"id": m, "cell": list(c), "orientation": ch.choice(ROTS)}
        for m, c in zip(ids, cells, strict=True)
    ]
    doc: dict[str, Any] = {
        "name": name,
        "modules": modules,
        "locks": "all",
        "anchor": "M0",
        "servicer": _servicer_above(cells),
        "goal": [],
    }
    w = World(doc)
    for m in modules:
        if ch.integer(0, spec.payload_one_in - 1) == 0:
            free = [f for f in FACES if add(w.at[m["id"]], w.world(m["id"], f)) not in w.cells]
            if free:
                m["payload"] = {ch.choice(free): "camera"}
    return doc


def _polycube(ch: Chooser, n: int, layers: int | None) -> list[Vec]:
    """n cells grown from [0, 0, 0], each a random empty neighbour of those before (the
    frontier kept sorted, so a draw picks the same cell whatever the set order)."""
    cells: list[Vec] = [(0, 0, 0)]
    taken = {cells[0]}
    frontier: list[Vec] = []
    known: set[Vec] = set()

    def admit(c: Vec) -> None:
        if c in taken or c in known or (layers is not None and not 0 <= c[2] < layers):
            return
        known.add(c)
        bisect.insort(frontier, c)

    for d in DIRS:
        admit(add(cells[0], d))
    for _ in range(1, n):
        if not frontier:
            raise ValueError(f"no room for {n} modules within {layers} layers")
        c = ch.choice(frontier)
        del frontier[bisect.bisect_left(frontier, c)]
        known.discard(c)
        taken.add(c)
        cells.append(c)
        for d in DIRS:
            admit(add(c, d))
    return cells


def _servicer_above(cells: list[Vec]) -> dict[str, Any]:
    """The start pose: over the client's middle, SERVICER_ABOVE cells over its top."""
    x = round(sum(c[0] for c in cells) / len(cells))
    y = round(sum(c[1] for c in cells) / len(cells))
    z = max(c[2] for c in cells) + SERVICER_ABOVE
    return {"cell": [x, y, z], "offset": [0, 0, 0], "orientation": SERVICER_DOWN}


class _Walker:
    """The validator's world of a document, with each module's face directions kept (a
    walk never turns a module), and the legality of single moves in it."""

    def __init__(self, doc: dict[str, Any]) -> None:
        self.w = World(doc)
        self.dirs = {m: {f: self.w.world(m, f) for f in FACES} for m in self.w.at}

    def grasp_faces(self, m: str) -> list[str]:
        """m's interface faces with an empty front."""
        w, at = self.w, self.w.at[m]
        return [f for f in FACES if w.interface(m, f) and add(at, self.dirs[m][f]) not in w.cells]

    def movable(self) -> list[str]:
        """Modules that pass the cheap pick rules (not the anchor, three empty neighbours, a
        face to grasp), in id order; `hangs_others` is the costly rule."""
        w = self.w
        return [
            m
            for m in sorted(w.at)
            if m != w.anchor and w.empty_around(w.at[m], None) >= 3 and self.grasp_faces(m)
        ]

    def hangs_others(self, m: str, face: str) -> bool:
        """Whether opening m's locks, with the gripper closed on `face`, leaves a module
        floating (something hangs from m)."""
        w = self.w
        saved = set(w.locks)
        w.locks = {lk for lk in w.locks if not any(p[0] == m for p in lk)}
        w.locks.add(frozenset({TOOL, (m, face)}))
        floating = bool(w.floating())
        w.locks = saved
        return floating

    def targets(self, m: str) -> list[Vec]:
        """Empty cells next to a module other than m, m's own cell left out, sorted."""
        w = self.w
        src = w.at[m]
        near = {add(c, d) for c, o in w.cells.items() if o != m for d in DIRS}
        return sorted(c for c in near if c != src and w.cells.get(c, m) == m)

    def place_face(self, m: str, t: Vec, faces: list[str]) -> str | None:
        """The first of the grasp `faces` with which m may be placed at t (module doc), or
        None if the place is not legal."""
        w, dirs = self.w, self.dirs
        if w.empty_around(t, m) < 3:
            return None
        lockable = False
        for f, d in dirs[m].items():
            o = w.cells.get(add(t, d), m)
            back = (-d[0], -d[1], -d[2])
            if o != m:
                if any(dirs[o][g] == back for g in w.payload[o]):
                    return None  # t is in front of o's payload
                if w.interface(m, f) and any(
                    dirs[o][g] == back and w.interface(o, g) for g in FACES
                ):
                    lockable = True
            if f in w.payload[m] and o != m:
                return None  # m's payload would face o
        if not lockable:
            return None
        for f in faces:
            if w.cells.get(add(t, dirs[m][f]), m) == m:
                return f
        return None

    def apply(self, move: Move) -> None:
        """Move the module and lock every touching interface pair it makes."""
        w, m = self.w, move.module
        w.locks = {lk for lk in w.locks if not any(p[0] == m for p in lk)}
        del w.cells[w.at[m]]
        w.at[m] = move.cell
        w.cells[move.cell] = m
        for f in FACES:
            other = w.touching(m, f)
            if other is not None and not any(other in lk for lk in w.locks):
                w.locks.add(frozenset({(m, f), other}))


Admit = Callable[[Move, int], bool]
"""A further test of a legal move, given the move and how many moves the walk has made."""


def random_move(
    ch: Chooser, walker: _Walker, admit: Admit | None = None, walked: int = 0
) -> Move | None:
    """A random legal move in the walker's world (a random module that can be picked, then
    a random cell it can be placed in) that `admit` also accepts, or None if there is
    none."""
    movable = walker.movable()
    while movable:
        m = movable.pop(ch.integer(0, len(movable) - 1))
        faces = walker.grasp_faces(m)
        if walker.hangs_others(m, faces[0]):
            continue
        targets = walker.targets(m)
        while targets:
            t = targets.pop(ch.integer(0, len(targets) - 1))
            face = walker.place_face(m, t, faces)
            if face is not None and (admit is None or admit(Move(m, t, face), walked)):
                return Move(m, t, face)
    return None


def add_goals(
    ch: Chooser, doc: dict[str, Any], moves: int, admit: Admit | None = None
) -> list[Move]:
    """Walk up to `moves` random legal moves from `doc`'s start (fewer if none is left),
    each also accepted by `admit` if given, and set `doc["goal"]` to where the moved modules
    end, in random order; the walk."""
    walker = _Walker(doc)
    start = dict(walker.w.at)
    walk: list[Move] = []
    for _ in range(moves):
        move = random_move(ch, walker, admit, len(walk))
        if move is None:
            break
        walker.apply(move)
        walk.append(move)
    at = walker.w.at
    moved = sorted(m for m in at if at[m] != start[m])
    orientation = {m["id"]: m.get("orientation", [0, 0, 0]) for m in doc["modules"]}
    doc["goal"] = [
        {"module": m, "cell": list(at[m]), "orientation": orientation[m]}
        for m in ch.permutation(moved)
    ]
    return walk


def random_task(
    ch: Chooser,
    spec: ClientSpec,
    moves: int,
    name: str = "random",
    admit: Callable[[dict[str, Any]], Admit] | None = None,
) -> RandomTask:
    """A random client of `spec` with goals from `moves` random legal moves (each also
    accepted by `admit(doc)`'s hook, if given)."""
    doc = grow_client(ch, spec, name)
    walk = add_goals(ch, doc, moves, admit(doc) if admit else None)
    return RandomTask(doc, walk)


def walk_steps(doc: dict[str, Any], walk: Sequence[Move]) -> list[dict[str, Any]]:
    """The walk as plan steps (pick, unlock the module's locks, place, lock every touching
    interface pair, open the gripper; no servicer moves, zero joints): a symbolic plan from
    `doc`'s start to its goals."""
    walker = _Walker(doc)
    w = walker.w
    steps: list[dict[str, Any]] = []
    for move in walk:
        m = move.module
        steps.append({"op": "pick", "arm": "worker", "module": m, "face": move.face,
                      "joints": [0.0] * 7})  # fmt: skip
        for lock in sorted(sorted(lk) for lk in w.locks if any(p[0] == m for p in lk)):
            steps.append({"op": "unlock", "a": list(lock[0]), "b": list(lock[1])})
        orientation = next(x.get("orientation", [0, 0, 0]) for x in doc["modules"] if x["id"] == m)
        steps.append({"op": "place", "arm": "worker", "module": m, "cell": list(move.cell),
                      "orientation": orientation, "joints": [0.0] * 7})  # fmt: skip
        walker.apply(move)
        for lock in sorted(sorted(lk) for lk in w.locks if any(p[0] == m for p in lk)):
            steps.append({"op": "lock", "a": list(lock[0]), "b": list(lock[1])})
        steps.append({"op": "unlock", "a": list(TOOL), "b": [m, move.face]})
    return steps
