"""The paper's two heuristics (section 6.5): Get Servicer Position, Get Place Position.

Both return ranked candidates (best first, deterministic) that the methods hand to the
engine as `Options`, so backtracking walks down the ranking.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import InitVar, dataclass, field

from oos.executive.domain.kinematics import Kinematics, Target, optional_part
from oos.executive.domain.no_pose import NoPoseMemo
from oos.executive.domain.operators import place_problem
from oos.executive.scenario.goals import Goal
from oos.executive.world.geometry import Cell, Face, ring, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WorldState


@dataclass
class PlanContext:
    """What the heuristics know beyond the state: the goals and search breadth.

    `order` is the goals in file order; `goals` (module -> Goal) and `goal_cells` (cell ->
    module) are derived from it. `max_options` bounds how many ranked candidates a
    heuristic hands to backtracking; `max_chain` how deep Move Somewhere may recurse
    (modules cleared to clear a module ...). `no_pose` holds the targets and scenes for
    which Get Servicer Position found no pose (`Methods.m_position_servicer`); the passes of
    one plan share it (`shared_no_pose`), as the answer does not depend on the depth.
    """

    kin: Kinematics
    order: tuple[Goal, ...]
    max_options: int = 4
    max_chain: int = 12
    shared_no_pose: InitVar[NoPoseMemo | None] = None
    no_pose: NoPoseMemo = field(init=False)
    goals: dict[str, Goal] = field(init=False)
    goal_cells: dict[Cell, str] = field(init=False)

    def __post_init__(self, shared_no_pose: NoPoseMemo | None) -> None:
        self.no_pose = NoPoseMemo(self.kin) if shared_no_pose is None else shared_no_pose
        self.goals = {g.module: g for g in self.order}
        self.goal_cells = {g.cell: g.module for g in self.order}

    def satisfied(self, state: WorldState, module: str) -> bool:
        """The module has a goal and is at it (or has no goal at all)."""
        g = self.goals.get(module)
        return g is None or (state.cell_of[module] == g.cell and state.rot_of[module] == g.rot)


CONFIRMS_PER_SEARCH = 128
"""Most poses one Get Servicer Position confirms (IK + collision; a no costs some tens of
microseconds, most of them proofs made before any IK): a breadth limit like
`PlanContext.max_options`, counted, so deterministic. Of 2,252 searches that found a pose
in 200 seeded random tasks, 2 needed more than 128 and none more than 210, while a search
that finds none asked up to 1,001. With it those 200 tasks summed 2.9 s of planning instead
of 4.2 s, all still solved (48 lost one)."""


def servicer_positions(
    state: WorldState, kin: Kinematics, targets: Sequence[Target], held: str | None
) -> Iterator[ServicerPose]:
    """Get Servicer Position: poses from which the coming actions' targets are reachable,
    best first, as a lazy stream.

    Intersects `poses_reaching([t1])`, `([t1, t2])`, ... and keeps the last non-empty set
    (the pose that serves the most consecutive actions); within it the workspace model's
    rating order stands. Poses where the servicer body does not fit or the first target
    fails IK + collision are dropped; if the longest set has none left, shorter prefixes
    are tried. Each pose is confirmed only when it is asked for, so candidates that
    backtracking never reaches cost nothing. The state must be the same whenever the
    stream advances (the engine restores it). At most `CONFIRMS_PER_SEARCH` poses are
    confirmed, so "none" means none among that many of the best rated. The body checks of
    a set go through the kinematics' optional `fitting` (ArmKinematics.fitting: many poses
    per call) where it has one, else `servicer_fits` pose by pose: the same poses either
    way. After the first refusal, the kinematics' optional `tool_blocked` may end the
    search (`_tool_blocked`)."""
    sets: list[Sequence[ServicerPose]] = []
    for n in range(1, len(targets) + 1):
        got = kin.poses_reaching(targets[:n])
        if not got:
            break
        sets.append(got)
    cell, face = targets[0]
    here = state.pose
    asked: list[ServicerPose] = []  # confirmed or refused, in order
    before: set[ServicerPose] = set()  # those of longer prefixes: a shorter one skips them
    fitting = optional_part(kin, "fitting")
    for poses in reversed(sets):
        fit: Iterator[ServicerPose] = (
            fitting(state, poses)
            if fitting is not None
            else (p for p in poses if kin.servicer_fits(state, p))
        )
        found = False
        for p in fit:
            if p == here or p in before:
                continue
            if len(asked) == CONFIRMS_PER_SEARCH:
                return
            asked.append(p)
            if kin.confirm(state, p, cell, face, held) is not None:
                found = True
                yield p
            elif len(asked) == 1 and _tool_blocked(kin, state, cell, face, held):
                return  # the tool's place is the target's: every other pose is refused too
        if found:
            return
        before = set(asked)


def _tool_blocked(
    kin: Kinematics, state: WorldState, cell: Cell, face: Face, held: str | None
) -> bool:
    """Whether the kinematics' optional `tool_blocked` (ArmKinematics.tool_blocked) says the
    tool grasping the target would stand in a module or in front of a payload: then no pose
    confirms it. Asked after a search's first refusal, not before its first pose (most
    searches confirm their first), it spares a search that finds no pose up to
    `CONFIRMS_PER_SEARCH` refusals."""
    blocked = optional_part(kin, "tool_blocked")
    return blocked is not None and bool(blocked(state, cell, face, held))


_Scored = list[tuple[tuple[int, int, int, int, int, Cell], Cell]]
"""Rated cells: ((moving, reach, onward, near_busy, dist, cell), cell), best first once sorted."""

_NEAR = 20
"""Face-steps within which Get Place Position takes the nearest step that has candidates;
past them it rates the whole client (a far place is chosen on its merits, not its distance)."""


def _cells_near(state: WorldState, start: Cell, avoid: set[Cell]) -> Iterator[list[Cell]]:
    """Empty cells next to modules reachable from `start` through occupied cells, one list
    per face-step of that search (the cells next to the modules it reaches at that step,
    sorted; empty if they are all in `avoid`): local candidates first, farther ones only if
    asked for. Each cell comes once: those it yields join `avoid`."""
    seen = {start}
    frontier = [start]
    occupant = state.occupant
    while frontier:
        nxt = []
        empty: list[Cell] = []
        for c in frontier:
            for n in ring(c):
                if n in seen:
                    continue
                if n in occupant:
                    seen.add(n)
                    nxt.append(n)
                elif n not in avoid:
                    avoid.add(n)
                    empty.append(n)
        empty.sort()
        yield empty
        frontier = nxt


def get_place_position(
    state: WorldState,
    ctx: PlanContext,
    module: str,
    busy_modules: tuple[str, ...],
    busy_cells: tuple[Cell, ...],
) -> list[Cell]:
    """Temporary cells for the held `module`, best first (paper: Get Place Position).

    A candidate is empty, placeable (three empty neighbours, gripper and payload rules),
    has one to three neighbours of which one it can lock to that is not busy, and is no
    pending goal cell and no reserved cell. Cells are searched outward from the module,
    one face-step through the client at a time, and the candidates come from the nearest
    step that has any, if one does within `_NEAR` steps, else from the whole client: the
    cost grows with the client only when nothing is near.
    Ranking among them: a support that stays (no unmet goal of its own) first, then
    reachable from the current pose, then a pose exists that reaches both it and the
    module's goal (so the transfer to the goal is possible), then not next to a busy
    module, then closeness, then cell order. The module's own goal is handled by the
    caller (Place Somewhere tries it first).
    """
    avoid = set(busy_cells)
    grasped = state.grasped_face() or 0
    gdir = world_face(state.rot_of[module], grasped)  # the grasped face, as held now
    scored: _Scored = []
    # (`avoid` gains every cell the search yields, so none is rated twice.)
    for step, cells in enumerate(_cells_near(state, state.cell_of[module], avoid), start=1):
        if cells:
            _rate_cells(state, ctx, module, gdir, busy_modules, cells, scored)
        if scored and step <= _NEAR:
            break
    scored.sort()
    return _ranked_onward(ctx, module, grasped, gdir, scored[: 3 * ctx.max_options])


def _ranked_onward(
    ctx: PlanContext,
    module: str,
    grasped: int,
    gdir: int,
    scored: _Scored,
) -> list[Cell]:
    """The best `max_options` of `scored` (sorted, onward term still 0) once the onward
    term is filled in. It costs a workspace query per cell, so it is worked out in rank
    order and only until the best are known: within a run of equal (support, reach) terms
    the cells with onward 0 keep their order and come first."""
    k = ctx.max_options
    goal = ctx.goals.get(module)
    if goal is None:
        return [c for _, c in scored[:k]]
    to_goal = (goal.cell, world_face(goal.rot, grasped))
    out: list[Cell] = []
    i = 0
    while i < len(scored) and len(out) < k:
        run = scored[i][0][:2]
        onward: list[Cell] = []  # cells from which a pose also reaches the goal
        others: list[Cell] = []
        while i < len(scored) and scored[i][0][:2] == run and len(out) + len(onward) < k:
            c = scored[i][1]
            (onward if ctx.kin.poses_reaching(((c, gdir), to_goal)) else others).append(c)
            i += 1
        # Either the run is used up, or enough onward cells are known for the rest.
        out += onward + others
    return out[:k]


def _rate_cells(
    state: WorldState,
    ctx: PlanContext,
    module: str,
    gdir: int,
    busy_modules: tuple[str, ...],
    cells: list[Cell],
    scored: _Scored,
) -> None:
    """Rate `cells` as places for the held `module`, whose grasped face points in world
    direction `gdir`, into `scored`."""
    kin = ctx.kin
    home = state.cell_of[module]
    rot = state.rot_of[module]
    for c in cells:
        owner = ctx.goal_cells.get(c)
        if owner is not None and owner != module:
            continue
        # (Plain loops, not comprehensions: this runs for every cell searched.)
        around = state.around(c)
        neighbours = 0
        near_busy = 0
        for o in around:
            if o is not None and o != module:
                neighbours += 1
                near_busy += o in busy_modules
        if not 1 <= neighbours <= 3 or place_problem(state, module, c, rot, around):
            continue
        supported = False
        moving = 1
        for _, (b, _face) in state.touching_interfaces(module, c, rot, around):
            if b not in busy_modules:
                supported = True
                if ctx.satisfied(state, b):
                    moving = 0
                    break
        if not supported:
            continue
        reach = 0 if kin.reaches(state.pose, c, gdir) else 1
        onward = 0  # filled in by _ranked_onward for the best candidates
        dist = abs(c[0] - home[0]) + abs(c[1] - home[1]) + abs(c[2] - home[2])
        scored.append(((moving, reach, onward, near_busy, dist, c), c))


def regrasp_cells(
    state: WorldState,
    ctx: PlanContext,
    module: str,
    grasp: int,
    target: tuple[Cell, int],
    busy_cells: tuple[Cell, ...],
) -> list[Cell]:
    """Temporary cells for a regrasp of `module` (not held yet) picked by local face
    `grasp` on its way to `target`, best first, at most `max_options`.

    A candidate passes Get Place Position's rules for a temporary place (with the gripper
    on `grasp`) and leaves another interface face free that also fits the place at the
    target (its front empty there), so that the module can be picked again by it: the
    point of the regrasp. Ranked: a pose reaching that face both at the cell and at the
    target first (pick again and place from one pose), then Get Place Position's terms."""
    rot = state.rot_of[module]
    gdir = world_face(rot, grasp)
    goal_cell, goal_rot = target
    then = state.around(goal_cell)
    faces = state.specs[module].faces
    others = [
        f
        for f in range(6)
        if f != grasp and faces[f] == INTERFACE and then[world_face(goal_rot, f)] in (None, module)
    ]
    if not others:
        return []
    avoid = set(busy_cells)
    scored: _Scored = []
    for step, cells in enumerate(_cells_near(state, state.cell_of[module], avoid), start=1):
        if cells:
            _rate_cells(state, ctx, module, gdir, (module,), cells, scored)
        if len(scored) >= 3 * ctx.max_options or (scored and step > _NEAR):
            break
    scored.sort()
    ranked: list[tuple[int, int, Cell]] = []
    for i, (_, c) in enumerate(scored):
        around = state.around(c)
        if around[gdir] not in (None, module):
            continue  # where the gripper would be
        best = 2
        for f in others:
            d = world_face(rot, f)
            if around[d] not in (None, module):
                continue
            onward = ctx.kin.poses_reaching(((c, d), (goal_cell, world_face(goal_rot, f))))
            best = min(best, 0 if onward else 1)
            if best == 0:
                break
        if best < 2:
            ranked.append((best, i, c))
    ranked.sort()
    return [c for _, _, c in ranked[: ctx.max_options]]
