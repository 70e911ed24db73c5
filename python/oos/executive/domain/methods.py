"""The paper's methods (section 6.4) as PyHop methods over `WorldState`.

Task names (compound unless noted):
    process_goal()                       Process Goal: take the unmet goals up one by one
    restore(skipped)                     put temporarily displaced non-goal modules back
                                         (these two: `goal_methods.py`, the rest here)
    move(m, cell, rot)                   Move: clear obstacles, then Pick and Place
    move_somewhere(m, busy_m, busy_c, depth)  Move Somewhere: clear, Pick, Place Somewhere
    move_back(m)                         a Move home that clears nothing (cheap or nothing)
    pick_m(m, next_cell, next_rot)       Pick: Position Servicer, pick, Unlock each lock
    place_m(m, cell, rot)                Place: Position Servicer, place, Lock all, open gripper
    place_somewhere(m, busy_m, busy_c)   Place Somewhere: Get Place Position, then place
    lock_m(a, b) / unlock_m(a, b)        Lock / Unlock: nothing if already so
    position_for(targets, held)          Position Servicer: nothing if reachable now
Operators: position_servicer, pick, place, lock, unlock (`operators.py`).

`busy_m` are modules an outer Move is clearing for (they will move, so nothing may be
hung on them); `busy_c` are cells that must stay free (targets and the neighbourhoods the
outer moves need); `depth` counts the Move Somewhere levels above (bounded by the pass's
`max_chain`). Obstacles are cleared one at a time and the Move re-evaluated, so each
decision sees the state the previous clearing left.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial
from itertools import islice

from oos.executive.domain.common import (
    attachable,
    payload_blockers,
    payloads_facing,
    unlock_all,
)
from oos.executive.domain.goal_methods import GoalMethods
from oos.executive.domain.heuristics import (
    PlanContext,
    get_place_position,
    regrasp_cells,
    servicer_positions,
)
from oos.executive.domain.kinematics import Target
from oos.executive.domain.operators import Operators, place_problem
from oos.executive.htn import Domain, Failure, Options, Task
from oos.executive.world.geometry import (
    FACE_NAMES,
    Cell,
    neighbour,
    ring,
    world_face,
    world_faces,
)
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WORKER_TOOL, Neighbours, WorldState
from oos.msgs.names import WORKER_ARM

Decomposition = list[Task] | Options | Failure


def build_domain(ctx: PlanContext) -> Domain:
    """The OOS domain: operators bound to `ctx.kin`, methods reading `ctx`'s goals."""
    d = Domain("oos")
    ops = Operators(ctx.kin)
    for name in ("position_servicer", "pick", "place", "lock", "unlock"):
        d.declare_operator(name, getattr(ops, name))
    g = GoalMethods(ctx)
    d.declare_methods("process_goal", g.m_process_goal)
    d.declare_methods("restore", g.m_restore)
    m = Methods(ctx)
    d.declare_methods("move", m.m_move)
    d.declare_methods("move_somewhere", m.m_move_somewhere)
    d.declare_methods("move_back", m.m_move_back)
    d.declare_methods("pick_m", m.m_pick)
    d.declare_methods("place_m", m.m_place)
    d.declare_methods("place_somewhere", m.m_place_somewhere)
    d.declare_methods("place_at", m.m_place_at)
    d.declare_methods("lock_m", m.m_lock)
    d.declare_methods("unlock_m", m.m_unlock)
    d.declare_methods("position_for", m.m_position_servicer)
    return d


class Methods:
    """The methods that move modules; `ctx` carries goals, kinematics and breadth limits."""

    def __init__(self, ctx: PlanContext) -> None:
        self.ctx = ctx
        self.kin = ctx.kin

    # ---------------------------------------------------------------- Move / Move Somewhere
    def m_move(
        self, state: WorldState, m: str, cell: Cell, rot: int, budget: int = 1
    ) -> Decomposition:
        """Move m to (cell, rot): clear, one at a time, the occupant of the target, modules
        whose payload faces it or that m's payloads would face, what hangs from m, then
        neighbours that make m or the target inaccessible; then Pick and Place. `budget`:
        how many more approach clearances (`_clearances`) this Move may make."""
        if state.cell_of[m] == cell and state.rot_of[m] == rot:
            return []
        if m == state.anchor:
            return Failure(f"move: {m} is the anchor and never moves")
        if state.anchor in payloads_facing(state, cell, m):  # the anchor never moves
            blocked = state.payload_facing(cell, ignore=m)
            return Failure(f"move {m}: goal cell {list(cell)} must stay empty: {blocked}")
        if not attachable(state, m, cell, rot):
            return Failure(f"move {m}: no interface to lock to next to {list(cell)} yet")
        busy_m = (m,)
        busy_c = (cell, *ring(cell), *ring(state.cell_of[m]))
        if state.taken() == m:
            return [*unlock_all(state, m), ("place_m", m, cell, rot)]
        clear = self._obstacles(state, m, busy_m, busy_c, target=(cell, rot), depth=1)
        if clear is not None:
            return _then(clear, ("move", m, cell, rot, budget))
        return [("pick_m", m, cell, rot, True, budget), ("place_m", m, cell, rot)]

    def m_move_somewhere(
        self,
        state: WorldState,
        m: str,
        busy_m: tuple[str, ...],
        busy_c: tuple[Cell, ...],
        depth: int,
    ) -> Decomposition:
        """Move m out of the way: clear what m needs, Pick, Place Somewhere."""
        if m == state.anchor:
            return Failure(f"move_somewhere: {m} is the anchor and never moves")
        if depth > self.ctx.max_chain:
            return Failure(f"move_somewhere {m}: obstacle chain longer than {self.ctx.max_chain}")
        inner_m = (*busy_m, m)
        inner_c = (*busy_c, *ring(state.cell_of[m]))
        clear = self._obstacles(state, m, inner_m, inner_c, target=None, depth=depth + 1)
        if clear is not None:
            return _then(clear, ("move_somewhere", m, busy_m, busy_c, depth))
        goal = self.ctx.goals.get(m)
        nxt = (goal.cell, goal.rot) if goal is not None else (None, None)
        return [("pick_m", m, *nxt), ("place_somewhere", m, busy_m, busy_c)]

    def m_move_back(self, state: WorldState, m: str) -> Decomposition:
        """Move a displaced module home if nothing is in the way."""
        cell, rot = state.home[m]
        if cell in state.occupant or state.dependents(m):
            return Failure(f"move_back {m}: home {list(cell)} is taken or others hang from it")
        if state.empty_neighbours(state.cell_of[m]) < 3 or state.payload_facing(cell, ignore=m):
            return Failure(f"move_back {m}: not accessible or home is blocked")
        return [("pick_m", m, cell, rot), ("place_m", m, cell, rot)]

    def _obstacles(
        self,
        state: WorldState,
        m: str,
        busy_m: tuple[str, ...],
        busy_c: tuple[Cell, ...],
        target: tuple[Cell, int] | None,
        depth: int,
    ) -> Options | Failure | None:
        """The next module to move out of the way for moving m (by Move Somewhere tasks at
        `depth`), as ranked Options; None if m can be picked (and placed at `target`) now."""
        if target is not None:
            occ = state.occupant.get(target[0])
            if occ is not None and occ != m:
                return self._clear(
                    (occ,), busy_m, busy_c, state, f"{occ} occupies the goal cell", depth
                )
            facing = payloads_facing(state, target[0], m)
            if facing:
                why = f"payloads of {list(facing)} face the goal cell"
                return self._clear(facing, busy_m, busy_c, state, why, depth)
            facing = payload_blockers(state, m, *target)
            if facing:
                return self._clear(
                    facing, busy_m, busy_c, state, f"{list(facing)} face the payload of {m}", depth
                )
        deps = state.dependents(m)
        if deps and target is not None:
            leans = {b[0] for _, b in state.touching_interfaces(m, *target)}
            if leans and leans <= set(deps):
                return Failure(
                    f"move {m}: its goal leans only on {sorted(leans)}, which hang from {m}"
                )
        if deps:
            # A dependent with none of its own first: clearing a chain from its free end
            # keeps Move Somewhere one level deep, however long the chain.
            # The rest of the chain moves too: the cleared module must not lean on it.
            carriers = state.carriers(m, deps)
            free_end = next((d for d in deps if d not in carriers), None)
            if free_end is not None:
                rest = tuple(d for d in deps if d != free_end)
                rings: tuple[Cell, ...] = ()
                for d in rest:
                    rings += ring(state.cell_of[d])
                return self._clear(
                    (free_end,), (*busy_m, *rest), (*busy_c, *rings), state,
                    f"{deps} hang from {m}", depth,
                )  # fmt: skip
            lockmates = [b[0] for _, b in state.module_locks(m) if b[0] in deps]
            first = lockmates[:1] or deps[:1]
            return self._clear(tuple(first), busy_m, busy_c, state, f"{deps} hang from {m}", depth)
        cell = state.cell_of[m]
        near = state.around(cell)
        if state.empty_neighbours(cell, around=near) < 3 or not self._grasp_faces(
            state, m, target, near
        ):
            around = [n for n in near if n is not None]
            ranked = self._rank(state, around, target[0] if target else None)
            movable = [o for o in ranked if o not in busy_m]
            if (
                movable
                or target is None
                or state.empty_neighbours(cell, around=near) < 3
                or not self._grasp_faces(state, m, None, near)
            ):
                return self._clear(ranked, busy_m, busy_c, state, f"{m} blocked", depth)
            # Free faces now, none of them free at the target, nothing movable around:
            # only a regrasp (pick_m) can do it.
        if target is not None and state.empty_neighbours(target[0], ignore=m) < 3:
            walls = [n for c in ring(target[0]) if (n := state.occupant.get(c)) and n != m]
            ranked = self._rank(state, walls, target[0])
            return self._clear(ranked, busy_m, busy_c, state, "goal enclosed", depth)
        return None

    def _grasp_faces(
        self,
        state: WorldState,
        m: str,
        target: tuple[Cell, int] | None,
        here: Neighbours | None = None,
    ) -> list[int]:
        """Interface faces of m with an empty front now (and at the target, if known);
        `here`: `state.around(m's cell)`, if the caller has it."""
        out = []
        faces = state.specs[m].faces
        now = world_faces(state.rot_of[m])
        if here is None:
            here = state.around(state.cell_of[m])
        there: Neighbours | None = None  # the target's neighbours, m's faces there
        then = now
        if target is not None:
            there, then = state.around(target[0]), world_faces(target[1])
        for local in range(6):
            if faces[local] != INTERFACE or here[now[local]] is not None:
                continue
            if there is not None:
                o = there[then[local]]
                if o is not None and o != m:
                    continue
            out.append(local)
        return out

    def _rank(self, state: WorldState, around: list[str], target: Cell | None) -> tuple[str, ...]:
        """Neighbours worth moving away: not the anchor; unmet goals first (they move
        anyway), then those the target cell does not need as support, then fewest
        dependents, then id."""
        movable = [n for n in around if n != state.anchor]
        near = set(ring(target)) if target is not None else set()
        key = {
            n: (
                self.ctx.satisfied(state, n),
                state.cell_of[n] in near,
                len(state.dependents(n)),
                n,
            )
            for n in movable
        }
        return tuple(sorted(movable, key=key.__getitem__))

    def _clear(
        self,
        mods: tuple[str, ...],
        busy_m: tuple[str, ...],
        busy_c: tuple[Cell, ...],
        state: WorldState,
        why: str,
        depth: int,
    ) -> Options | Failure:
        choices = [o for o in mods if o not in busy_m and o != state.anchor]
        if not choices:
            return Failure(f"cannot clear: {why}, and nothing movable is in the way")
        return Options(
            tuple(
                [("move_somewhere", o, busy_m, busy_c, depth)]
                for o in choices[: self.ctx.max_options]
            )
        )

    # ---------------------------------------------------------------- Pick / Place
    def m_pick(
        self,
        state: WorldState,
        m: str,
        next_cell: Cell | None,
        next_rot: int | None,
        regrasp: bool = False,
        budget: int = 0,
    ) -> Decomposition:
        """Pick m by one of its free interface faces (those that also fit the coming place
        first): Position Servicer for both actions, pick, then Unlock each module lock.

        A face whose coming place is known to have no servicer pose (the no-pose memo,
        keyed by the scene the place will see, which picking does not change) is left out.
        With `regrasp` (a Move to `next_cell`), once those faces are used up, backtracking
        gets the regrasps: pick by any free face, put m down at a temporary cell
        (`heuristics.regrasp_cells`) and pick it again, for the place, by a face that fits
        there (docs/planner.md, "Regrasp"); then, with `budget` left, the approach
        clearances (`_clearances`)."""
        target = (next_cell, next_rot) if next_cell is not None and next_rot is not None else None
        faces = self._grasp_faces(state, m, target)
        here = state.cell_of[m]
        unlocks: list[Task] = [("unlock_m", a, b) for a, b in state.module_locks(m)]
        choices = []
        memo = bool(self.ctx.no_pose)  # (nothing is known blocked before a search fails)
        for local in faces:
            targets: list[Target] = [(here, state.world_dir(m, local))]
            if target is not None:
                place = (target[0], world_face(target[1], local))
                if memo and self.ctx.no_pose.known(state, place, m):
                    continue
                targets.append(place)
            choices.append(
                [
                    ("position_for", tuple(targets), None),
                    ("pick", WORKER_ARM, m, FACE_NAMES[local]),
                    *unlocks,
                ]
            )
        # Faces reachable from where the servicer already is go first (no repositioning).
        pose = state.pose
        choices.sort(key=lambda c: not self.kin.reaches(pose, *c[0][1][0]))
        if regrasp and target is not None:
            more = partial(self._regrasps, state, m, target, unlocks, budget)
            if choices:
                return Options(tuple(choices), more)
            regrasps = more()
            first = next(regrasps, None)
            if first is not None:
                return Options((first,), lambda: regrasps)
        if not choices:
            why = "no free interface face to grasp" if not faces else "no face fits the place"
            return Failure(f"pick {m}: {why}")
        return Options(tuple(choices))

    def _regrasps(
        self,
        state: WorldState,
        m: str,
        target: tuple[Cell, int],
        unlocks: list[Task],
        budget: int,
    ) -> Iterator[list[Task]]:
        """The regrasps of a Move of m to `target`, worked out only when backtracking
        reaches them: for each free face (`f1`) and temporary cell that `regrasp_cells`
        offers, pick by f1, Place Somewhere there, then pick again for the place (no
        second regrasp). The temporary cell must not be the goal cell or its ring."""
        here = state.cell_of[m]
        busy_c = (target[0], *ring(target[0]))
        for local in self._grasp_faces(state, m, None):
            pick: Target = (here, state.world_dir(m, local))
            if self.ctx.no_pose.known(state, pick, None):
                continue
            cells = regrasp_cells(state, self.ctx, m, local, target, busy_c)
            for cell in cells:
                yield [
                    ("position_for", (pick,), None),
                    ("pick", WORKER_ARM, m, FACE_NAMES[local]),
                    *unlocks,
                    ("place_at", m, cell),
                    ("pick_m", m, *target),
                ]
        if budget > 0:
            yield from self._clearances(state, m, target, budget)

    def _clearances(
        self, state: WorldState, m: str, target: tuple[Cell, int], budget: int
    ) -> Iterator[list[Task]]:
        """Approach clearances of a Move of m to `target`, once its picks and regrasps are
        used up: where Get Servicer Position has found no pose for a face of m (picked where
        it stands, or placed at the target), a module next to the way in to that face
        (`approach`) whose removal lets a pose serve it (asked with the module taken out of
        the scene for the question, and put back) and that can be picked as it stands
        (`_free_to_pick`) is moved somewhere first, then the Move again, with one clearance
        less."""
        here = state.cell_of[m]
        goal, rot = target
        faces = state.specs[m].faces
        busy_c = (goal, *ring(goal), *ring(here))
        tried: set[str] = set()
        asked = 0  # questions with a module out of the scene (each a pose search)
        for local in range(6):
            if faces[local] != INTERFACE:
                continue
            ends: tuple[tuple[Target, str | None], ...] = (
                ((here, state.world_dir(m, local)), None),
                ((goal, world_face(rot, local)), m),
            )
            for (cell, face), held in ends:
                front = state.occupant.get(neighbour(cell, face))
                if front not in (None, m) or not self.ctx.no_pose.known(state, (cell, face), held):
                    continue
                way = approach(cell, face)
                for x in self._rank(state, _occupants(state, way, (m, *tried)), goal):
                    tried.add(x)
                    if not self._free_to_pick(state, x):
                        continue
                    if asked == _CLEARANCE_QUESTIONS:
                        return
                    asked += 1
                    if self._clears(state, x, (cell, face), held):
                        yield [
                            ("move_somewhere", x, (m,), (*busy_c, *way), 1),
                            ("move", m, goal, rot, budget - 1),
                        ]

    def _free_to_pick(self, state: WorldState, x: str) -> bool:
        """x can be picked without clearing anything first (three empty neighbours, a free
        interface face, nothing hanging from it): a clearance moves no chain of modules."""
        return (
            state.empty_neighbours(state.cell_of[x]) >= 3
            and not state.has_dependents(x)
            and bool(self._grasp_faces(state, x, None))
        )

    def _clears(self, state: WorldState, x: str, target: Target, held: str | None) -> bool:
        """Whether Get Servicer Position finds a pose for `target` with x out of the scene:
        x is put in a far cell for the question and back at once (the state's undo log). A
        search that finds nothing goes into the no-pose memo under the scene it saw (x
        away), so the same question is not asked twice."""
        mark = state.mark()
        state.move_module(x, _FAR, state.rot_of[x])
        try:
            if self.ctx.no_pose.known(state, target, held):
                return False  # asked before, in the same scene
            found = next(servicer_positions(state, self.kin, [target], held), None) is not None
            if not found:
                self.ctx.no_pose.add(state, target, held)
            return found
        finally:
            state.undo_to(mark)

    def m_place_at(self, state: WorldState, m: str, cell: Cell) -> Decomposition:
        """A temporary place of the held m at `cell` (its turn kept), locked to one module
        that stays: the middle of a regrasp."""
        return self._place(state, m, cell, state.rot_of[m], (m,))

    def m_place(self, state: WorldState, m: str, cell: Cell, rot: int) -> Decomposition:
        """Position Servicer, place, Lock every touching interface, open the gripper."""
        return self._place(state, m, cell, rot, None)

    def _place(
        self, state: WorldState, m: str, cell: Cell, rot: int, temp_busy: tuple[str, ...] | None
    ) -> Decomposition:
        """Place decomposition; a temporary place (`temp_busy` given) locks to one support
        only, one that is not busy, preferring one with no unmet goal."""
        grasped = state.grasped_face()
        if state.taken() != m or grasped is None:
            if temp_busy is None and state.cell_of[m] == cell and state.rot_of[m] == rot:
                return []  # an approach clearance's Move has placed it already
            return Failure(f"place {m}: the arm does not hold it")
        target: Target = (cell, world_face(rot, grasped))
        pairs = state.touching_interfaces(m, cell, rot)
        if not pairs:
            return Failure(f"place {m}: nothing to lock to at {list(cell)}, it would float")
        if temp_busy is not None:
            free = [p for p in pairs if p[1][0] not in temp_busy]
            stable = [p for p in free if self.ctx.satisfied(state, p[1][0])]
            pairs = (stable or free)[:1]
            if not pairs:
                return Failure(f"place {m}: only busy modules to lock to at {list(cell)}")
        return [
            ("position_for", (target,), m),
            ("place", WORKER_ARM, m, cell, rot),
            *[("lock_m", a, b) for a, b in pairs],
            ("unlock_m", WORKER_TOOL, (m, FACE_NAMES[grasped])),
        ]

    def m_place_somewhere(
        self, state: WorldState, m: str, busy_m: tuple[str, ...], busy_c: tuple[Cell, ...]
    ) -> Decomposition:
        """Place Somewhere: m's own goal if it can go there now, else the cells of Get
        Place Position, locked to one module that stays. Only the first choice is worked
        out now; the others (Get Place Position itself, if the goal will do) only if
        backtracking asks for them."""
        goal = self.ctx.goals.get(m)
        first: list[Task] | None = None
        if (
            goal is not None
            and goal.cell not in busy_c
            and place_problem(state, m, goal.cell, goal.rot) is None
            and attachable(state, m, goal.cell, goal.rot)
        ):
            got = self._place(state, m, goal.cell, goal.rot, None)
            if isinstance(got, list):
                first = got

        def temporary() -> Iterator[list[Task]]:
            for cell in get_place_position(state, self.ctx, m, busy_m, busy_c):
                got = self._place(state, m, cell, state.rot_of[m], busy_m)
                if isinstance(got, list):
                    yield got

        rest = temporary()
        if first is None:
            first = next(rest, None)
            if first is None:
                return Failure(f"place_somewhere {m}: no free cell to put it")
        return Options((first,), lambda: rest)

    def m_lock(self, state: WorldState, a: tuple[str, str], b: tuple[str, str]) -> Decomposition:
        """Lock: nothing to do if already locked."""
        return [] if state.locked(a, b) else [("lock", a, b)]

    def m_unlock(self, state: WorldState, a: tuple[str, str], b: tuple[str, str]) -> Decomposition:
        """Unlock: nothing to do if not locked."""
        return [("unlock", a, b)] if state.locked(a, b) else []

    # ---------------------------------------------------------------- Position Servicer
    def m_position_servicer(
        self, state: WorldState, targets: tuple[Target, ...], held: str | None
    ) -> Decomposition:
        """Nothing if the first target is reachable now, else the poses of Get Servicer
        Position (which also serve as many of the following targets as possible)."""
        cell, face = targets[0]
        if self.kin.reaches(state.pose, cell, face) and (
            self.kin.confirm(state, state.pose, cell, face, held) is not None
        ):
            return []
        # A failed search depends only on the scene around the first target (not on the
        # current pose, which was just refused, nor on the later targets, whose poses all
        # reach the first): the no-pose memo remembers it.
        if self.ctx.no_pose.known(state, targets[0], held):
            return Failure(f"no servicer pose found for face {FACE_NAMES[face]} at {list(cell)}")
        # Get Servicer Position, lazily: the first pose now, the others (each confirmed by
        # IK + collision, up to max_options in all) only if backtracking asks for them.
        poses = servicer_positions(state, self.kin, targets, held)
        first = next(poses, None)
        if first is None:
            self.ctx.no_pose.add(state, targets[0], held)
            return Failure(f"no servicer pose found for face {FACE_NAMES[face]} at {list(cell)}")
        rest = islice(poses, self.ctx.max_options - 1)
        if held is None and len(targets) > 1:
            # A pick's further poses matter only if its place can still be served: once the
            # place's search has failed in the scene it will see (which the pick's pose does
            # not change), no other pick pose is tried.
            more = partial(self._pick_poses, state, rest, targets[1], state.occupant[cell])
            return Options(([("position_servicer", first)],), more)
        return Options(
            ([("position_servicer", first)],), lambda: ([("position_servicer", p)] for p in rest)
        )

    def _pick_poses(
        self, state: WorldState, rest: Iterator[ServicerPose], place: Target, m: str
    ) -> Iterator[list[Task]]:
        """A pick's further poses from `rest`, until the coming `place` of m is known to
        have no pose (then none of them can matter). Asked before the next pose is taken:
        taking it costs the search its confirmations."""
        while not self.ctx.no_pose.known(state, place, m):
            p = next(rest, None)
            if p is None:
                return
            yield [("position_servicer", p)]


_CLEARANCE_QUESTIONS = 8
"""Most modules a Move's approach clearances ask about (best ranked first): each question is
a Get Servicer Position search, most of which find nothing."""
_FAR: Cell = (1 << 20, 1 << 20, 1 << 20)
"""Where `_clears` puts a module for a question: far from every client."""


def approach(cell: Cell, face: int) -> tuple[Cell, ...]:
    """The cells around the way in to the face of the module at `cell` pointing in world
    direction `face`: around its front cell, the cell beyond and around it (where the
    gripper and wrist pass), the module's own cell left out."""
    front = neighbour(cell, face)
    beyond = neighbour(front, face)
    out = [c for c in ring(front) if c != cell]
    return (*out, beyond, *ring(beyond))


def _occupants(state: WorldState, cells: tuple[Cell, ...], skip: tuple[str, ...]) -> list[str]:
    """The modules in `cells` other than the anchor and `skip`, each once, in cell order."""
    out: list[str] = []
    for c in cells:
        o = state.occupant.get(c)
        if o is not None and o != state.anchor and o not in skip and o not in out:
            out.append(o)
    return out


def _then(first: Options | Failure, task: Task) -> Decomposition:
    """Each alternative of `first` (those it would work out later too), then `task`."""
    if isinstance(first, Failure):
        return first
    choices = tuple([*c, task] for c in first.choices)
    more = first.more
    if more is None:
        return Options(choices)
    return Options(choices, lambda: ([*c, task] for c in more()))
