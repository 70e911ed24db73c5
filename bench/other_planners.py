"""The paper's stack problems (section 7) solved by a classical planner and by ours, same run.

docs/performance.md asks for a comparison with other planners on the same problems, measured
in the same run; the paper compared its HTN planner with Metric-FF ("1 to 60 seconds for
comparable problem sizes"). Here the classical planner is pyperplan (pure Python STRIPS:
greedy best-first search with the FF heuristic hFF, like Metric-FF; optionally FF-style
enforced hill-climbing, hadd, blind search). Per problem of
`executive.scenario.writer.stack_scenario(N, k, reverse)` it prints:

- oos, real kinematics: `plan_goals` with a fresh `ArmKinematics(arm, model)` per run over
  the LWR 4+ workspace model from `kin_core.workspace.load_or_build`, exactly as
  bench/paper_tables.py times it (median of `--repeats`, round-robin, parse not timed);
- oos, symbolic: the same `plan_goals` with kinematics that accept every pose and face
  (`executive.domain.kinematics.SymbolicKinematics`: `reaches` is always
  true, so the planner never moves the servicer and no IK runs). This is the like-for-like
  column: pyperplan sees no kinematics either. (tests/executive/fake_kinematics.py is not
  used: it is a geometric stand-in for the arm's reach, not "no kinematics", and it makes
  the planner add position_servicer steps.)
- pyperplan: wall time of parse + ground + search inside a child process (interpreter
  start-up excluded; one run per problem, not a median), the plan length, or "timeout"
  after `--timeout` seconds. pyperplan is pure Python like oos, so the language is the
  same on both sides; Metric-FF is C, so the paper's 1-60 s is not comparable in
  absolute terms, only in kind.

The PDDL model (one domain and problem per scenario, written by `encode`; `--pddl-dir`
keeps the files). It is propositional STRIPS: the generator grounds the grid geometry in
Python, because lifted STRIPS cannot say "every other neighbour cell is empty" (that needs
ADL `forall`/conditional effects, which pyperplan does not support), and pyperplan's own
grounder would enumerate the full cross product of a lifted action's parameters. pyperplan
still parses and grounds the files itself. Facts: `(at m c)`, `(empty c)`, `(occ c)`,
`(lk c d)` / `(nolk c d)` (a lock between cell c and its neighbour in direction d, kept on
both cells; locked modules never move, so a lock can live on the cell pair),
`(handempty)`, `(holding m)`, `(from c)`, `(lifted)`, `(placed c)`. Actions, in the oos
step vocabulary (each oos pick is `pick, unlock, place, lock, release`, like the oos plans
with symbolic kinematics):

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
seconds. The oos planner is not
restricted to any grid (with N = 10, k = 9 reversed it uses y = -2). The small grid is
generous to pyperplan: fewer cells, fewer actions, less search.

Every pyperplan plan is checked twice: (1) replayed on this file's own STRIPS semantics
(each action's preconditions hold; the goal holds at the end), and (2) translated into oos
plan steps (pick face +z, locks and unlocks on the touching faces) and replayed through
`executive.domain.operators` with the symbolic kinematics, the exact section 3 rules
without reachability, then the goals are checked. The oos plans of both columns are
replayed through the same operators. The counts are printed under the table.

Run: .venv/bin/python bench/other_planners.py [--blocks 10,12] [--moves 1,3] [--timeout S]
     [--configs gbf-hff,ehs-hff,gbf-hadd,bfs-blind] [--repeats R] [--grid plane|slab]
     [--pddl-dir DIR] [--no-real] [--json]
Without pyperplan it prints how to install it and exits 0.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import logging
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from paper_tables import KinFactory, time_plan, timed_rounds

from oos.data import ARMS
from oos.executive.domain.kinematics import SymbolicKinematics
from oos.executive.domain.steps import replay_symbolic
from oos.executive.scenario.loader import Scenario, parse_scenario
from oos.executive.scenario.writer import stack_scenario
from oos.executive.world.geometry import FACE_NAMES, Cell, neighbour
from oos.executive.world.state import INTERFACE

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = (10, 12, 14, 16, 20)
MOVES = (1, 3, 6, 9)
DEFAULT_BLOCKS = (10, 20)
DEFAULT_MOVES = (1, 3, 6, 9)
"""The default subset, N = 10, 20 with every k and both orders (16 problems), takes about
2 minutes on 2 cores; the paper's full grid (`--blocks 10,12,14,16,20`) about 3.5."""
DIRS = ("px", "nx", "py", "ny", "pz", "nz")
"""PDDL names of the six directions, in the FACE_NAMES order `+x -x +y -y +z -z`."""
GRIP = 4
"""The gripper always takes the +z face (index into DIRS / FACE_NAMES)."""
NEED_FREE = 3
"""Accessibility (docs/domain.md): at least this many of the 6 neighbour cells empty."""
CONFIGS: dict[str, tuple[str, str | None, str]] = {
    "gbf-hff": ("gbf", "hff", "pyperplan GBFS+hFF"),
    "ehs-hff": ("ehs", "hff", "pyperplan EHC+hFF"),
    "gbf-hadd": ("gbf", "hadd", "pyperplan GBFS+hadd"),
    "bfs-blind": ("bfs", None, "pyperplan BFS (blind)"),
}
"""`--configs` names -> (pyperplan search, heuristic, column title)."""
WORKER_MEMORY_MB = 4096
"""Address-space limit of a pyperplan child, so a long search cannot exhaust the machine."""
INSTALL_HINT = f"{sys.executable} -m pip install pyperplan  (pure Python, from PyPI)"


# ------------------------------------------------------------------------------ PDDL model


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


# ------------------------------------------------------------------------------ plan checks


def replay_strips(enc: Encoding, plan: Sequence[str]) -> str | None:
    """Replays pyperplan's plan (action names, as `(name)`) on this file's own STRIPS
    semantics; None if every precondition and the goal hold, else what failed."""
    state = set(enc.init)
    for i, raw in enumerate(plan):
        a = enc.by_name.get(raw.strip("() "))
        if a is None:
            return f"step {i}: unknown action {raw}"
        if not a.pre <= state:
            return f"step {i} {a.name}: precondition {sorted(a.pre - state)[0]} does not hold"
        state = (state - a.delete) | a.add
    if not enc.goal <= state:
        return f"goal {sorted(enc.goal - state)[0]} does not hold"
    return None


def to_oos_steps(enc: Encoding, sc: Scenario, plan: Sequence[str]) -> list[dict[str, Any]]:
    """The PDDL plan as oos plan steps (docs/domain.md#files JSON): the gripper on the +z
    face, locks and unlocks between the touching faces of the two cells."""
    names = {n: c for c, n in enc.cells.items()}
    where = {c: m for c, m in sc.state.occupant.items()}
    held: str | None = None
    grip = ["worker", "tool"]
    steps: list[dict[str, Any]] = []
    for raw in plan:
        kind, *args = enc.by_name[raw.strip("() ")].step
        if kind == "pick":
            held = args[0]
            steps.append({"op": "pick", "arm": "worker", "module": held, "face": FACE_NAMES[GRIP]})
        elif kind == "place":
            cell = args[1]
            where = {c: m for c, m in where.items() if m != args[0]}
            where[cell] = args[0]
            place = {"op": "place", "arm": "worker", "module": args[0], "cell": list(cell)}
            steps.append(place | {"orientation": [0, 0, 0]})
        elif kind == "release":
            steps.append({"op": "unlock", "a": grip, "b": [held, FACE_NAMES[GRIP]]})
            held = None
        else:  # lock or unlock between the module in cell c and its neighbour towards d
            c, d = names[args[0]], args[1]
            a = [where[c], FACE_NAMES[d]]
            b = [where[neighbour(c, d)], FACE_NAMES[d ^ 1]]
            steps.append({"op": kind, "a": a, "b": b})
    return steps


def replay_oos(doc: dict[str, Any], steps: Sequence[dict[str, Any]]) -> str | None:
    """Replays oos steps through the operators (exact section 3 rules, no reachability)
    and checks goals and an empty arm; None if the plan is valid."""
    errors = replay_symbolic(doc, steps)
    return errors[0] if errors else None


# ------------------------------------------------------------------------- pyperplan child


def worker_main() -> None:
    """Child process: read a job (JSON on stdin), run pyperplan, print a JSON result.
    Runs in its own process so the parent can enforce the time limit by killing it."""
    job = json.loads(sys.stdin.read())
    limit = WORKER_MEMORY_MB * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    planner = importlib.import_module("pyperplan.planner")
    parser_mod = importlib.import_module("pyperplan.pddl.parser")
    grounding = importlib.import_module("pyperplan.grounding")
    expanded: list[int] = []
    _capture_expansions(expanded)
    t0 = time.perf_counter()
    parser = parser_mod.Parser(job["domain"], job["problem"])
    problem = parser.parse_problem(parser.parse_domain())
    t1 = time.perf_counter()
    task = grounding.ground(problem)
    t2 = time.perf_counter()
    grounded = {"parse_ms": (t1 - t0) * 1e3, "ground_ms": (t2 - t1) * 1e3,
                "operators": len(task.operators), "facts": len(task.facts)}  # fmt: skip
    print(json.dumps(grounded), flush=True)  # the parent keeps this line on a timeout
    search = planner.SEARCHES[job["search"]]
    try:
        if job["heuristic"] is None:
            plan = search(task)
        else:
            plan = search(task, planner.HEURISTICS[job["heuristic"]](task))
    except MemoryError:
        print(json.dumps({"error": f"out of memory ({WORKER_MEMORY_MB} MB)"}))
        return
    t3 = time.perf_counter()
    names = None if plan is None else [op.name for op in plan]
    result = {
        "search_ms": (t3 - t2) * 1e3,
        "total_ms": (t3 - t0) * 1e3,
        "expansions": expanded[-1] if expanded else None,
        "plan": names,
        "pyperplan_replay": None if plan is None else _replay_task(task, plan),
    }
    print(json.dumps(result), flush=True)


def _capture_expansions(out: list[int]) -> None:
    """pyperplan reports its expansion count only by logging ("N Nodes expanded")."""

    class Grab(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            msg = record.getMessage()
            if msg.endswith("Nodes expanded"):
                out.append(int(msg.split()[0]))

    root = logging.getLogger()
    root.setLevel(logging.INFO)
    root.handlers = [Grab()]


def _replay_task(task: Any, plan: Sequence[Any]) -> bool:
    """pyperplan's own task model applies the plan and tests the goal."""
    state = task.initial_state
    for op in plan:
        if not op.applicable(state):
            return False
        state = op.apply(state)
    return bool(task.goal_reached(state))


def write_pddl(enc: Encoding, folder: Path) -> tuple[Path, Path]:
    """The domain and problem files of `enc` in `folder`."""
    domain, problem = to_pddl(enc)
    paths = (folder / f"{enc.name}-domain.pddl", folder / f"{enc.name}.pddl")
    paths[0].write_text(domain, encoding="utf-8")
    paths[1].write_text(problem, encoding="utf-8")
    return paths


def run_pyperplan(files: tuple[Path, Path], config: str, timeout: float) -> dict[str, Any]:
    """One pyperplan configuration on the PDDL `files` in a child process, killed after
    `timeout` seconds (what it printed until then is kept)."""
    search, heuristic, _ = CONFIGS[config]
    job = {"domain": str(files[0]), "problem": str(files[1]), "search": search,
           "heuristic": heuristic}  # fmt: skip
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, __file__, "--worker"],
            input=json.dumps(job),
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired as e:
        partial = e.stdout.decode() if isinstance(e.stdout, bytes) else e.stdout or ""
        out = _merge_lines(partial)
        out.update(timeout=True, wall_ms=(time.perf_counter() - t0) * 1e3)
        return out
    out = _merge_lines(proc.stdout)
    out.update(timeout=False, wall_ms=(time.perf_counter() - t0) * 1e3)
    if proc.returncode != 0 or "total_ms" not in out:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        out.setdefault("error", f"pyperplan failed: {tail}")
    return out


def _merge_lines(stdout: str) -> dict[str, Any]:
    """The child's JSON lines (after grounding, after the search) as one dict."""
    out: dict[str, Any] = {}
    for line in stdout.splitlines():
        if line.startswith("{"):
            out.update(json.loads(line))
    return out


# ------------------------------------------------------------------------------ oos planner

Problem = tuple[int, int, bool]


def problem_name(p: Problem) -> str:
    """The scenario's own name, e.g. stack-10-move-3-reversed."""
    name: str = stack_scenario(*p)["name"]
    return name


def real_kinematics(db: Path | None) -> tuple[KinFactory | None, str]:
    """A factory of fresh `ArmKinematics` over the LWR 4+ workspace model (loaded once),
    as bench/paper_tables.py does; (None, why) if kin_core cannot be used."""
    try:
        kin_core = importlib.import_module("kin_core")
        workspace = importlib.import_module("oos.kin_core.workspace")
        arm_kinematics = importlib.import_module("oos.executive.domain.arm_kinematics")
    except ImportError as e:
        return None, f"kin_core not importable ({e}); real-kinematics column skipped"
    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    t0 = time.perf_counter()
    model, info = workspace.load_or_build(arm, db or workspace.default_db_path())
    note = f"workspace model {info.reason} in {time.perf_counter() - t0:.1f} s"
    return (lambda: arm_kinematics.ArmKinematics(arm, model)), note


def time_ours(
    problems: Sequence[Problem], kin: KinFactory, repeats: int
) -> dict[Problem, dict[str, Any]]:
    """Median wall time of `plan_goals` per problem over `repeats` round-robin rounds, as
    bench/paper_tables.py times it; the plan's length and its oos replay."""
    time_plan(stack_scenario(10, 3, True), kin)  # warm-up: imports, first C++ calls
    times, first = timed_rounds(problems, kin, repeats)
    rows = {}
    for p in problems:
        out = first[p]
        steps = out.steps or []
        rows[p] = {
            "median_ms": statistics.median(times[p]),
            "ok": out.ok,
            "steps": len(steps),
            "picks": sum(1 for s in steps if s["op"] == "pick"),
            "failure": out.failure,
            "replay": replay_oos(stack_scenario(*p), steps) if out.ok else out.failure,
        }
    return rows


# ------------------------------------------------------------------------------ the report


def run_classical(
    problems: Sequence[Problem], configs: Sequence[str], timeout: float, grid: str, keep: Path
) -> dict[tuple[Problem, str], dict[str, Any]]:
    """Every configuration on every problem, each plan checked twice (module docstring)."""
    rows: dict[tuple[Problem, str], dict[str, Any]] = {}
    for p in problems:
        doc = stack_scenario(*p)
        sc = parse_scenario(doc)
        enc = encode(sc, grid)
        files = write_pddl(enc, keep)
        for cfg in configs:
            r = run_pyperplan(files, cfg, timeout)
            if r.get("plan") is not None:
                r["strips_replay"] = replay_strips(enc, r["plan"])
                r["oos_replay"] = replay_oos(doc, to_oos_steps(enc, sc, r["plan"]))
                r["steps"] = len(r.pop("plan"))
            r["actions"] = len(enc.actions)
            rows[(p, cfg)] = r
            print(f"  {problem_name(p)} {cfg}: {_cell(r)}", file=sys.stderr, flush=True)
    return rows


def _cell(r: dict[str, Any]) -> str:
    """One pyperplan table cell: total ms (plan length), or why there is none."""
    if r.get("timeout"):
        return "timeout"
    if "error" in r:
        return str(r["error"])
    if r.get("steps") is None:
        return f"no plan ({r['total_ms']:.0f} ms)"
    return f"{r['total_ms']:.0f} ({r['steps']})"


def _ours_cell(r: dict[str, Any] | None) -> str:
    if r is None:
        return "-"
    if not r["ok"]:
        return f"no plan: {r['failure']}"
    return f"{r['median_ms']:.2f} ({r['steps']})"


@dataclass
class Results:
    """Everything one run measured, for the table and the JSON line."""

    problems: list[Problem]
    configs: list[str]
    real: dict[Problem, dict[str, Any]] | None
    sym: dict[Problem, dict[str, Any]]
    classical: dict[tuple[Problem, str], dict[str, Any]]
    real_note: str
    elapsed_s: float


def print_table(res: Results) -> None:
    """The markdown table: one row per problem, ms (plan length in steps); the last two
    columns are the size of the PDDL task and pyperplan's parse + ground time in the
    first configuration's run (the same files for every configuration)."""
    titles = ["oos real kin. ms (steps)", "oos symbolic ms (steps)"]
    titles += [f"{CONFIGS[c][2]} ms (steps)" for c in res.configs]
    titles += ["PDDL actions", "of which parse + ground ms"]
    print("| problem | " + " | ".join(titles) + " |")
    print("| --- |" + " --- |" * len(titles))
    for p in res.problems:
        cells = [_ours_cell(res.real.get(p) if res.real else None), _ours_cell(res.sym[p])]
        cells += [_cell(res.classical[(p, c)]) for c in res.configs]
        first = res.classical[(p, res.configs[0])]
        prep = first.get("parse_ms", 0.0) + first.get("ground_ms", 0.0)
        cells += [str(first["actions"]), f"{prep:.0f}" if "ground_ms" in first else "-"]
        print(f"| {problem_name(p)} | " + " | ".join(cells) + " |")


def _parse_list(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in text.split(",") if x)


def _args() -> argparse.Namespace:
    doc = __doc__ or ""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--blocks", type=_parse_list, default=DEFAULT_BLOCKS,
                        help=f"N values, comma separated (default {DEFAULT_BLOCKS}; "
                             f"the paper: {BLOCKS})")  # fmt: skip
    parser.add_argument("--moves", type=_parse_list, default=DEFAULT_MOVES,
                        help=f"k values (default {DEFAULT_MOVES}; the paper: {MOVES})")  # fmt: skip
    parser.add_argument("--orders", choices=("both", "forward", "reversed"), default="both")
    parser.add_argument("--timeout", type=float, default=60.0, help="s per pyperplan run")
    parser.add_argument("--configs", default="gbf-hff",
                        help=f"pyperplan configurations: {','.join(CONFIGS)}")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=5, help="oos runs per problem (median)")
    parser.add_argument("--grid", choices=("plane", "slab"), default="plane")
    parser.add_argument("--pddl-dir", type=Path, default=None, help="keep the PDDL files here")
    parser.add_argument("--db", type=Path, default=None, help="workspace model cache")
    parser.add_argument("--no-real", action="store_true", help="skip the real kinematics")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    return parser.parse_args()


def main() -> None:
    args = _args()
    if args.worker:
        worker_main()
        return
    configs = [c for c in args.configs.split(",") if c]
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown or not configs:
        raise SystemExit(f"--configs: give some of {list(CONFIGS)} (unknown: {unknown})")
    if importlib.util.find_spec("pyperplan") is None:
        print("pyperplan is not installed, so there is no classical planner to compare with.")
        print(f"Install it with: {INSTALL_HINT}")
        print("Note: skipped, nothing measured.")
        if args.json:
            print(json.dumps({"skipped": "pyperplan not installed"}))
        return
    orders = {"both": (False, True), "forward": (False,), "reversed": (True,)}[args.orders]
    problems = [(n, k, rev) for rev in orders for n in args.blocks for k in args.moves if k < n]
    t_start = time.perf_counter()
    factory, real_note = (None, "real kinematics skipped (--no-real)")
    if not args.no_real:
        factory, real_note = real_kinematics(args.db)
    real = time_ours(problems, factory, args.repeats) if factory else None
    sym = time_ours(problems, SymbolicKinematics, args.repeats)
    with tempfile.TemporaryDirectory(prefix="oos-pddl-") as tmp:
        folder = args.pddl_dir or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        classical = run_classical(problems, configs, args.timeout, args.grid, folder)
    res = Results(problems, configs, real, sym, classical, real_note,
                  time.perf_counter() - t_start)  # fmt: skip
    report(args, res)
    if args.json:
        print(json.dumps(_json(args, res)))


def report(args: argparse.Namespace, res: Results) -> None:
    """Prints the header, the table and the plan checks."""
    print(
        f"oos planner (median of {args.repeats} runs) vs pyperplan (one run, limit "
        f"{args.timeout:.0f} s, parse + ground + search), same stack problems, ms (plan steps)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; {res.real_note}; PDDL grid {args.grid}"
    )
    print()
    print_table(res)
    print()
    solved = [r for r in res.classical.values() if "steps" in r]
    strips_ok = sum(1 for r in solved if r["strips_replay"] is None)
    oos_ok = sum(1 for r in solved if r["oos_replay"] is None)
    own_ok = sum(1 for r in solved if r["pyperplan_replay"])
    print(
        f"pyperplan plans: {len(solved)} of {len(res.classical)} runs found one; valid on "
        f"this file's STRIPS semantics: {strips_ok}, on pyperplan's task model: {own_ok}, "
        f"as oos steps through executive.domain.operators (symbolic kinematics): {oos_ok}"
    )
    for (p, cfg), r in res.classical.items():
        for key in ("strips_replay", "oos_replay"):
            if r.get(key):
                print(f"  {problem_name(p)} {cfg} {key}: {r[key]}")
    ours = [r for table in (res.real or {}, res.sym) for r in table.values()]
    print(
        f"oos plans: {sum(1 for r in ours if r['replay'] is None)} of {len(ours)} valid "
        "as replayed through the operators (symbolic kinematics)"
    )
    print(
        "The paper (section 7; docs/performance.md): its HTN planner took 2.2-22.6 ms "
        "(Table 1) and 2.0-1429 ms, one 21 s outlier (Table 2); Metric-FF took 1 to 60 s "
        "on comparable problems."
    )
    print(f"whole run: {res.elapsed_s:.1f} s")


def _json(args: argparse.Namespace, res: Results) -> dict[str, Any]:
    """The JSON line: per problem the oos rows and every pyperplan run."""
    results = []
    for p in res.problems:
        n, k, rev = p
        row: dict[str, Any] = {"scenario": problem_name(p), "blocks": n, "move": k,
                               "reversed": rev, "oos_symbolic": res.sym[p]}  # fmt: skip
        if res.real:
            row["oos_real"] = res.real[p]
        row["pyperplan"] = {c: res.classical[(p, c)] for c in res.configs}
        results.append(row)
    return {"repeats": args.repeats, "timeout_s": args.timeout, "grid": args.grid,
            "cpu_count": os.cpu_count(), "elapsed_s": res.elapsed_s,
            "results": results}  # fmt: skip


if __name__ == "__main__":
    main()
