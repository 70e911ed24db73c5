"""Cheap proofs that no plan exists, for the planner to answer no quickly and say why.

Every proof here is SOUND: it refuses a task only if no sequence of the operators of
docs/domain.md reaches its goals. Each rests on one fact, that some modules never move:

- The anchor never moves (`pick` refuses it).
- A module that can never be picked where it stands never moves (`immovable`).

The cells of modules that never move are occupied for the whole plan ("fixed" cells). What
then cannot happen in any plan:

- a pick or place needs three empty neighbours of the module's cell (`pick`, `place`): a
  cell with four or more fixed neighbours never gets them;
- a pick or place needs the cell in front of the grasped face empty: a fixed front never is;
- a pick or place needs a servicer pose whose workspace model reaches the face and whose
  body overlaps no module (and, for a place, not the target cell): a pose whose body covers a
  fixed cell never serves. This proof is used only with kinematics whose `poses_reaching`
  lists EVERY pose that reaches a target (`inverse_complete`, as `ArmKinematics` says): then
  no other pose can serve either. IK and collision are not asked: they can only refuse more.

Without a proof the search runs and, when it finds no plan, names the goal and the blocked
condition as before (docs/planner.md, "Failures"). The proofs cost a few set lookups per
module and goal, and the first pose of a cached workspace answer per face near fixed cells.
"""

from __future__ import annotations

from collections.abc import Iterable

from oos.executive.domain.kinematics import Kinematics, optional_part
from oos.executive.scenario.goals import Goal
from oos.executive.world.geometry import FACE_NAMES, Cell, Face, neighbour, ring, world_face
from oos.executive.world.state import INTERFACE, WorldState

Fixed = dict[Cell, str]
"""Cells occupied for the whole plan, by module."""


def complete_inverse(kin: Kinematics) -> bool:
    """Whether `kin.poses_reaching` lists every pose that reaches a target (the kinematics
    say so with a true `inverse_complete` attribute, as ArmKinematics does). Only then does an
    empty list of usable poses prove that no pose serves: a stand-in that lists a few poses,
    or SymbolicKinematics (which lists none and needs none), proves nothing by it."""
    return bool(optional_part(kin, "inverse_complete"))


def enclosed(cell: Cell, fixed: Fixed, ignore: str | None = None) -> bool:
    """Four or more of `cell`'s neighbours are fixed: it never has the three empty
    neighbours a pick of a module there or a place there needs (sound: fixed cells stay
    occupied)."""
    walls = 0
    for c in ring(cell):
        o = fixed.get(c)
        if o is not None and o != ignore:
            walls += 1
    return walls >= 4


def face_served(
    kin: Kinematics, cell: Cell, face: Face, fixed: Fixed, complete: bool, module: str
) -> bool:
    """Whether a pick or place of `module` at `cell` by the face pointing in world direction
    `face` is not ruled out by the fixed cells: its front is not fixed and (with a complete
    inverse model) some pose reaching it has a body clear of the fixed cells and of `cell`.

    Sound: the front must be empty and the body must overlap no module and not the target;
    fixed cells are occupied throughout, and with `complete` every pose that could serve is
    among those listed. The first pose usually passes, so this is cheap where nothing is
    fixed nearby."""
    front = neighbour(cell, face)
    if front in fixed and fixed[front] != module:
        return False
    if not complete:
        return True
    near = [c for c in fixed if fixed[c] != module]
    for pose in kin.poses_reaching(((cell, face),)):
        if kin.body_occupies(pose, cell):
            continue
        if not any(kin.body_occupies(pose, c) for c in near):
            return True
    return False


def never_picked(
    state: WorldState, kin: Kinematics, m: str, fixed: Fixed, complete: bool
) -> str | None:
    """Why m can never be picked where it stands, or None. Until its first pick, m keeps its
    cell and turn, so a pick needs, there: three empty neighbours (`enclosed`) and an
    interface face with an empty front and a servicer pose (`face_served`)."""
    if m == state.anchor:
        return f"{m} is the anchor"
    cell = state.cell_of[m]
    if enclosed(cell, fixed, ignore=m):
        return f"{m} at {list(cell)} never gets three empty neighbours: " + _walls(cell, fixed)
    faces = state.specs[m].faces
    for local in range(6):
        if faces[local] == INTERFACE and face_served(
            kin, cell, state.world_dir(m, local), fixed, complete, m
        ):
            return None
    return f"no face of {m} at {list(cell)} can ever be grasped (fronts or servicer poses blocked)"


def fixed_cells(
    state: WorldState, kin: Kinematics, complete: bool, rounds: int = 8
) -> tuple[Fixed, dict[str, str]]:
    """The cells of modules that never move: the anchor, then modules `never_picked` given
    the fixed cells so far, until nothing is added (at most `rounds` rounds; stopping early
    only proves less). Also why each module beyond the anchor never moves."""
    fixed: Fixed = {state.cell_of[state.anchor]: state.anchor}
    why: dict[str, str] = {}
    candidates = set(_near(fixed, state))
    for _ in range(rounds):
        added = []
        for m in sorted(candidates):
            if state.cell_of[m] in fixed:
                continue
            reason = never_picked(state, kin, m, fixed, complete)
            if reason is not None:
                added.append(m)
                why[m] = reason
        if not added:
            break
        for m in added:
            fixed[state.cell_of[m]] = m
        candidates = set(_near({state.cell_of[m]: m for m in added}, state))
    return fixed, why


def goal_refusal(
    state: WorldState,
    kin: Kinematics,
    goal: Goal,
    fixed: Fixed,
    why: dict[str, str],
    complete: bool,
) -> str | None:
    """Why `goal` can never be met, or None: its module never moves (and is not there), its
    cell stays occupied by a module that never moves, or no place there is possible (the
    cell enclosed by fixed cells, or no face of the module, turned as the goal says, served
    there)."""
    m, cell, rot = goal.module, goal.cell, goal.rot
    if state.cell_of[m] == cell and state.rot_of[m] == rot:
        return None
    if m in why:
        return f"goal {m}: it can never be picked: {why[m]}"
    owner = fixed.get(cell)
    if owner is not None and owner != m:
        reason = why.get(owner, f"{owner} is the anchor")
        return f"goal {m}: cell {list(cell)} stays occupied by {owner} ({reason})"
    if enclosed(cell, fixed, ignore=m):
        return (
            f"goal {m}: cell {list(cell)} can never be approached (three empty neighbours): "
            + _walls(cell, fixed)
        )
    faces = state.specs[m].faces
    for local in range(6):
        if faces[local] == INTERFACE and face_served(
            kin, cell, world_face(rot, local), fixed, complete, m
        ):
            return None
    names = [FACE_NAMES[world_face(rot, f)] for f in range(6) if faces[f] == INTERFACE]
    return (
        f"goal {m}: no servicer pose can ever place it at {list(cell)}: its faces "
        f"{', '.join(names)} there have a fixed module in front or no pose clear of the modules "
        "that never move"
    )


def proof(state: WorldState, goals: Iterable[Goal], kin: Kinematics) -> str | None:
    """The first goal that provably can never be met, with why (`goal_refusal`), or None.
    Nothing is proved while the arm holds a module (a replan): the held module's cell and the
    gripper are not yet where the rules above assume."""
    if state.taken() is not None:
        return None
    complete = complete_inverse(kin)
    fixed, why = fixed_cells(state, kin, complete)
    for g in goals:
        reason = goal_refusal(state, kin, g, fixed, why, complete)
        if reason is not None:
            return reason
    return None


def _near(cells: Fixed, state: WorldState) -> Iterable[str]:
    """Modules next to `cells` (a module there may have lost its last free side or face)."""
    for c in cells:
        for n in ring(c):
            o = state.occupant.get(n)
            if o is not None:
                yield o


def _walls(cell: Cell, fixed: Fixed) -> str:
    """The fixed neighbours of `cell`, for a reason."""
    return ", ".join(sorted({fixed[c] for c in ring(cell) if c in fixed})) + " never move"
