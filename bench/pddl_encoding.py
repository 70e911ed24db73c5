"""The stack scenarios as PDDL for a classical planner: propositional STRIPS, grounded here.

One domain and problem per scenario, written by `encode` and `to_pddl` (`--pddl-dir` of
bench/other_planners.py keeps the files). It is propositional STRIPS: the generator grounds
the grid geometry in Python, because lifted STRIPS cannot say "every other neighbour cell
is empty" (that needs ADL `forall`/conditional effects, which pyperplan does not support),
and pyperplan's own grounder would enumerate the full cross product of a lifted action's
parameters. pyperplan still parses and grounds the files itself. Facts: `(at m c)`,
`(empty c)`, `(occ c)`, `(lk c d)` / `(nolk c d)` (a lock between cell c and its neighbour
in direction d, kept on both cells; locked modules never move, so a lock can live on the
cell pair), `(handempty)`, `(holding m)`, `(from c)`, `(lifted)`, `(placed c)`. Actions, in
the oos step vocabulary (each oos pick is `pick, unlock, place, lock, release`, like the
oos plans with symbolic kinematics):

- `pick(m, c, d)`: the arm is empty, m is at c, m is not the anchor (no pick action
  exists for the anchor), and m's only lock is the one to its neighbour in direction d:
  m is a leaf of the lock graph. This is the "nothing floats" simplification: the exact
  rule (opening a lock must leave everything connected to the servicer) is graph
  reachability, which STRIPS cannot express compactly; nothing hangs from a leaf, so
  with the gripper on it its one lock can always be opened. The gripper takes the +z
  face (see the grid).
- `unlock(c, d)`: opens that lock. The pick's accessibility (at least 3 of the 6
  neighbour cells empty) is checked here: no other action applies between a pick and
  its unlock, so this is the pick-time check of docs/domain.md, and a pick of an
  inaccessible module is a dead end, never part of a plan. (The leaf test could live
  here too, but then every non-leaf module is a dead-end pick successor, and GBFS+hFF
  then timed out on every reversed problem with k >= 6.) Opening the lock lifts the
  module: its cell becomes empty, which is how "the held module's old cell counts as
  empty" for the place.
- `place(m, e)`: the lifted module m goes to empty cell e.
- `lock(e, s)`: locks the just-placed module to its occupied neighbour in direction s.
  Locks are closed only by the module just placed (what the oos Place method does).
- `release(e, s)`: opens the gripper; the placed module must be locked to a neighbour
  (nothing floats), and e must have at least 3 empty neighbour cells (place-time check;
  only locks changed since the place). Accessibility of a place target is therefore not
  a precondition of `place` itself: a place into a crowded cell is a dead end, not an
  illegal step, and no plan contains one.

A disjunction ("at least 3 of these cells are empty", "some lock exists") is split into
mutually exclusive conjunctive cases (the first empty cell in a fixed order, and so on),
so exactly one ground action applies per choice and pyperplan never evaluates duplicate
successors. Action names carry a suffix (`_v0`, `_v1`, ...) for the case.

Not modelled: servicer positioning and reachability (workspace model, IK, collision,
servicer body): none of them has a STRIPS form without kinematics; module orientation
(all modules are cubes with interfaces on all six faces and every module, goal and place
keeps orientation [0, 0, 0]; a rotated temporary place is never needed); payloads (the
stack has none); unlocking two modules when neither is held (never needed: the stack is a
path and every move takes a leaf).

The grid (`--grid`, default "plane") is what pyperplan may use: x from -k-1 to N (one cell
beyond the goal row and beyond the stack), y in -1..1, z = 0 only: 3 (N + k + 2) cells.
Cells outside it are empty and stay empty (they count as empty neighbours) and nothing is
placed there. In the plane every +z face fronts an empty cell outside the grid, so the
gripper on +z satisfies "the cell in front of the grasped face is empty" at pick and place
by construction. "slab" (y, z in -1..1, 9 (N + k + 2) cells) grips the +z face too; there
the cell above a module must be empty to pick or release it, and a module is never locked
through its +z face (a restriction the oos planner does not have). The slab has about 4
times the actions (35 000 at N = 20, k = 9), and pyperplan's parser alone then takes
seconds. The oos planner is not restricted to any grid (with N = 10, k = 9 reversed it uses
y = -2). The small grid is generous to pyperplan: fewer cells, fewer actions, less search.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oos.executive.scenario.loader import Scenario
from oos.executive.world.geometry import FACE_NAMES, Cell, neighbour
from oos.executive.world.state import INTERFACE

DIRS = ("px", "nx", "py", "ny", "pz", "nz")
"""PDDL names of the six directions, in the FACE_NAMES order `+x -x +y -y +z -z`."""
GRIP = 4
"""The gripper always takes the +z face (index into DIRS / FACE_NAMES)."""
NEED_FREE = 3
"""Accessibility (docs/domain.md): at least this many of the 6 neighbour cells empty."""


@dataclass(frozen=True)
class Action:
    """One ground STRIPS action; `step` says what oos step it stands for (for the replay)."""

    name: str
    pre: frozenset[str]
    add: frozenset[str]
    delete: frozenset[str]
    step: tuple[Any, ...]


@dataclass
class Encoding:
    """A stack scenario as a propositional STRIPS task (see the module docstring)."""

    name: str
    modules: list[str]
    cells: dict[Cell, str]
    init: frozenset[str]
    goal: frozenset[str]
    actions: list[Action]
    by_name: dict[str, Action] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.by_name = {a.name: a for a in self.actions}


def fact(*parts: str) -> str:
    """A fact in pyperplan's spelling, `(at m9 c_9_0_0)`, so both sides compare as strings."""
    return "(" + " ".join(parts) + ")"


def cell_name(c: Cell) -> str:
    """PDDL object name of a cell; names start with a letter and may hold '-' and '_'."""
    return f"c_{c[0]}_{c[1]}_{c[2]}"


def grid_cells(sc: Scenario, grid: str) -> list[Cell]:
    """The cells pyperplan may use: one beyond every module and goal along x, and the
    rows y in -1..1 (z = 0 for "plane", z in -1..1 for "slab")."""
    xs = [c[0] for c in sc.state.cell_of.values()] + [g.cell[0] for g in sc.goals]
    zs = (0,) if grid == "plane" else (-1, 0, 1)
    return [(x, y, z) for x in range(min(xs) - 1, max(xs) + 2) for y in (-1, 0, 1) for z in zs]


def at_least_empty(cells: Sequence[str], need: int) -> list[tuple[list[str], list[str]]]:
    """Mutually exclusive conjunctive cases of "at least `need` of `cells` are empty":
    each case is (cells that must be empty, cells that must be occupied), branching on the
    cells in order. Exactly one case holds in any state where the disjunction holds."""
    if need <= 0:
        return [([], [])]
    if len(cells) < need:
        return []
    head, rest = cells[0], cells[1:]
    with_head = [([head, *e], o) for e, o in at_least_empty(rest, need - 1)]
    without = [(e, [head, *o]) for e, o in at_least_empty(rest, need)]
    return with_head + without


def _free_sides(
    n: str, inside: list[tuple[int, str]], partner: int, outside: int
) -> list[frozenset[str]]:
    """Preconditions of each exclusive case of "cell n is accessible and the gripper's cell
    (in front of +z) is empty", given that the neighbour in direction `partner` holds the
    lock partner. Cells outside the grid are empty, so they count without a condition."""
    grip = [x for o, x in inside if o == GRIP]
    others = [x for o, x in inside if o not in (partner, GRIP)]
    need = NEED_FREE - outside - len(grip)
    return [
        frozenset([fact("empty", c) for c in grip + e] + [fact("occ", c) for c in o])
        for e, o in at_least_empty(others, need)
    ]


def _check_scenario(sc: Scenario) -> None:
    """The encoding assumes the stack's simplifications; refuse anything else."""
    for m, spec in sc.state.specs.items():
        if sc.state.rot_of[m] != 0 or any(k != INTERFACE for k in spec.faces):
            raise ValueError(f"{sc.name}: {m} is rotated or has a payload; not encodable here")
    if any(g.rot != 0 for g in sc.goals):
        raise ValueError(f"{sc.name}: a goal orientation is not [0, 0, 0]")


def encode(sc: Scenario, grid: str = "plane") -> Encoding:
    """The STRIPS task of a stack scenario: init and goal from the loaded scenario (module
    cells, its actual locks, the anchor, the goal cells), actions over `grid_cells`."""
    _check_scenario(sc)
    st = sc.state
    cells = {c: cell_name(c) for c in grid_cells(sc, grid)}
    inside: dict[str, list[tuple[int, str]]] = {}
    outside: dict[str, int] = {}
    for c, n in cells.items():
        around = [(d, cells.get(neighbour(c, d))) for d in range(6)]
        inside[n] = [(d, e) for d, e in around if e is not None]
        outside[n] = sum(1 for _, e in around if e is None)
    mods = {m: m.lower() for m in st.specs}
    actions: list[Action] = []
    for m in st.specs:
        if m != st.anchor:
            actions += _pick_place(mods[m], m, cells, inside)
    for n in cells.values():
        actions += _unlock(n, inside[n], outside[n])
        actions += _lock_release(n, inside[n], outside[n])
    init = {fact("handempty")}
    for c, n in cells.items():
        who = st.occupant.get(c)
        init.add(fact("occ", n) if who else fact("empty", n))
        if who:
            init.add(fact("at", mods[who], n))
        for d, _ in inside[n]:
            init.add(fact("lk" if _locked(sc, c, d) else "nolk", n, DIRS[d]))
    missing = [m for m, c in st.cell_of.items() if c not in cells]
    missing += [g.module for g in sc.goals if g.cell not in cells]
    if missing:
        raise ValueError(f"{sc.name}: {missing} outside the grid")
    goal = {fact("handempty")} | {fact("at", mods[g.module], cells[g.cell]) for g in sc.goals}
    return Encoding(sc.name, list(mods.values()), cells, frozenset(init), frozenset(goal), actions)


def _locked(sc: Scenario, c: Cell, d: int) -> bool:
    """Whether the module in cell c is locked to the one next to it in direction d."""
    st = sc.state
    a, b = st.occupant.get(c), st.occupant.get(neighbour(c, d))
    return bool(a and b and st.partner.get((a, FACE_NAMES[d])) == (b, FACE_NAMES[d ^ 1]))


def _pick_place(
    m: str, module: str, cells: dict[Cell, str], inside: dict[str, list[tuple[int, str]]]
) -> list[Action]:
    """pick(m, c, d) of a leaf locked towards d, and place(m, c): for every cell; the only
    actions that name a module."""
    out = []
    for c, n in cells.items():
        for d, _ in inside[n]:
            if d == GRIP:
                continue  # the gripper's face would touch the lock partner
            leaf = {fact("nolk", n, DIRS[o]) for o, _ in inside[n] if o != d}
            out.append(
                Action(
                    f"pick_{m}_{n}_{DIRS[d]}",
                    frozenset({fact("handempty"), fact("at", m, n), fact("lk", n, DIRS[d])} | leaf),
                    frozenset({fact("holding", m), fact("from", n)}),
                    frozenset({fact("handempty"), fact("at", m, n)}),
                    ("pick", module, c),
                )
            )
        out.append(
            Action(
                f"place_{m}_{n}",
                frozenset({fact("holding", m), fact("lifted"), fact("empty", n)}),
                frozenset({fact("at", m, n), fact("occ", n), fact("placed", n)}),
                frozenset({fact("holding", m), fact("lifted"), fact("empty", n)}),
                ("place", module, c),
            )
        )
    return out


def _unlock(n: str, inside: list[tuple[int, str]], outside: int) -> list[Action]:
    """unlock(n, d): the held module's lock (its only one, by the pick), if the module is
    accessible."""
    out = []
    for d, e in inside:
        if d == GRIP:
            continue  # no pick leaves a lock there
        mine, theirs = (n, DIRS[d]), (e, DIRS[d ^ 1])
        add = frozenset(
            {fact("nolk", *mine), fact("nolk", *theirs), fact("empty", n), fact("lifted")}
        )
        delete = frozenset(
            {fact("lk", *mine), fact("lk", *theirs), fact("from", n), fact("occ", n)}
        )
        for i, acc in enumerate(_free_sides(n, inside, d, outside)):
            pre = frozenset({fact("from", n), fact("lk", *mine)} | acc)
            out.append(Action(f"unlock_{n}_{DIRS[d]}_v{i}", pre, add, delete, ("unlock", n, d)))
    return out


def _lock_release(n: str, inside: list[tuple[int, str]], outside: int) -> list[Action]:
    """lock(n, s) of the just-placed module, and release(n, s): the gripper opens when the
    module's first lock (in direction order) is s and the cell is accessible."""
    out = []
    for j, (s, e) in enumerate(inside):
        if s == GRIP:
            continue  # the gripper's cell must stay empty, so nothing is there to lock to
        out.append(
            Action(
                f"lock_{n}_{DIRS[s]}",
                frozenset({fact("placed", n), fact("occ", e), fact("nolk", n, DIRS[s])}),
                frozenset({fact("lk", n, DIRS[s]), fact("lk", e, DIRS[s ^ 1])}),
                frozenset({fact("nolk", n, DIRS[s]), fact("nolk", e, DIRS[s ^ 1])}),
                ("lock", n, s),
            )
        )
        first = {fact("nolk", n, DIRS[o]) for o, _ in inside[:j]}
        for i, acc in enumerate(_free_sides(n, inside, s, outside)):
            out.append(
                Action(
                    f"release_{n}_{DIRS[s]}_v{i}",
                    frozenset({fact("placed", n), fact("lk", n, DIRS[s])} | first | acc),
                    frozenset({fact("handempty")}),
                    frozenset({fact("placed", n)}),
                    ("release", n, s),
                )
            )
    return out


def _facts_pddl(facts: Iterable[str], indent: str) -> str:
    return "\n".join(indent + f for f in sorted(facts))


def _effect_pddl(a: Action) -> str:
    parts = sorted(a.add) + [f"(not {f})" for f in sorted(a.delete)]
    return " ".join(parts)


def to_pddl(enc: Encoding) -> tuple[str, str]:
    """(domain, problem) text: typed STRIPS, objects as domain constants, one
    parameterless action per ground action."""
    dom = [
        f"(define (domain {enc.name})",
        "  (:requirements :strips :typing)",
        "  (:types module cell dir)",
        "  (:constants",
        "    " + " ".join(enc.modules) + " - module",
        "    " + " ".join(enc.cells.values()) + " - cell",
        "    " + " ".join(DIRS) + " - dir)",
        "  (:predicates (at ?m - module ?c - cell) (empty ?c - cell) (occ ?c - cell)",
        "    (lk ?c - cell ?d - dir) (nolk ?c - cell ?d - dir) (handempty)",
        "    (holding ?m - module) (from ?c - cell) (lifted) (placed ?c - cell))",
    ]
    for a in enc.actions:
        pre = " ".join(sorted(a.pre))
        dom.append(
            f"  (:action {a.name} :parameters ()\n"
            f"    :precondition (and {pre})\n    :effect (and {_effect_pddl(a)}))"
        )
    dom.append(")")
    prob = [
        f"(define (problem {enc.name}-problem) (:domain {enc.name})",
        "  (:init",
        _facts_pddl(enc.init, "    "),
        "  )",
        "  (:goal (and",
        _facts_pddl(enc.goal, "    "),
        "  )))",
    ]
    return "\n".join(dom) + "\n", "\n".join(prob) + "\n"


def write_pddl(enc: Encoding, folder: Path) -> tuple[Path, Path]:
    """The domain and problem files of `enc` in `folder`."""
    domain, problem = to_pddl(enc)
    paths = (folder / f"{enc.name}-domain.pddl", folder / f"{enc.name}.pddl")
    paths[0].write_text(domain, encoding="utf-8")
    paths[1].write_text(problem, encoding="utf-8")
    return paths
