"""Process Goal and the restore task (paper section 6.4): which goal to take up next.

    process_goal()      take the unmet goals up one by one, best ranked first
    restore(skipped)    put temporarily displaced non-goal modules back

The move methods (`methods.py`) do the moving; these only choose what to move next.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial

from oos.executive.domain.common import (
    payload_blockers,
    payloads_facing,
    release,
    unlock_all,
)
from oos.executive.domain.heuristics import PlanContext
from oos.executive.htn import Failure, Options, Task
from oos.executive.scenario.goals import Goal
from oos.executive.world.geometry import Cell, ring
from oos.executive.world.state import WorldState

Decomposition = list[Task] | Options | Failure


class GoalMethods:
    """The methods of process_goal and restore; `ctx` carries the goals."""

    def __init__(self, ctx: PlanContext) -> None:
        self.ctx = ctx

    def m_process_goal(self, state: WorldState) -> Decomposition:
        """Move the next unmet goal module, best ranked first (`_goal_runs`); after all
        goals, one more option puts a displaced non-goal module back home. With a module in
        the gripper, first put that down (`_put_down_held`)."""
        held = state.taken()
        if held is not None:
            return self._put_down_held(state, held)
        pending = [g for g in self.ctx.order if not self.ctx.satisfied(state, g.module)]
        if not pending:
            return []
        runs = self._goal_runs(state, pending)
        back = self._move_one_back(state)
        first = tuple(self._goal_moves(state, runs[0]))
        return Options(first, partial(self._later_goal_moves, state, runs[1:], back))

    def _goal_runs(self, state: WorldState, pending: list[Goal]) -> list[list[Goal]]:
        """The pending goals ranked by the flags of `_goal_flags`, most important first,
        file order breaking ties (the list order is not a hard order, docs/domain.md#files),
        in runs of equal flags. The fifth flag (`_pickable_later`) ranks within a run, and
        is worked out only for the runs that backtracking reaches."""
        pending_cells = {g.cell for g in pending}
        pending_modules = {g.module for g in pending}
        keyed = [(self._goal_flags(state, g, pending_cells, pending_modules), g) for g in pending]
        keyed.sort(key=lambda kg: kg[0])  # stable: file order within a run
        runs: list[list[Goal]] = []
        last: tuple[bool, ...] | None = None
        for k, g in keyed:
            if k != last:
                runs.append([])
                last = k
            runs[-1].append(g)
        return runs

    def _goal_flags(
        self, state: WorldState, g: Goal, pending_cells: set[Cell], pending_modules: set[str]
    ) -> tuple[bool, bool, bool, bool]:
        """What makes a goal worse, most important first: it has nothing to lock to yet, or
        its payload would face a module; it could lock only to modules that still have to
        move; it would touch a module that still has to move (and hinder its pick); it would
        wall in another pending goal cell (so goals fill from the inside out)."""
        # (Plain loops rather than any(...): this runs for every pending goal each time.)
        m, cell, rot = g.module, g.cell, g.rot
        occupants = state.around(cell)
        supports = {b[0] for _, b in state.touching_interfaces(m, cell, rot, occupants)}
        stays = False
        for o in supports:
            if self.ctx.satisfied(state, o):
                stays = True
                break
        pending_near = pending_modules.intersection(occupants)
        pending_near.discard(m)
        walls_in = False
        for c in ring(cell):
            if c in pending_cells and state.empty_neighbours(c, ignore=m) <= 3:
                walls_in = True
                break
        return (
            not supports
            or bool(payload_blockers(state, m, cell, rot))
            or bool(payloads_facing(state, cell, m, occupants)),
            not stays,
            bool(pending_near),
            walls_in,
        )

    def _pickable_later(self, state: WorldState, g: Goal) -> bool:
        """The fifth flag: the goal's module cannot be picked straight away (blocked, or
        others hang from it); its cost grows with what hangs, hence asked last."""
        m = g.module
        return state.empty_neighbours(state.cell_of[m]) < 3 or state.has_dependents(m)

    def _goal_moves(self, state: WorldState, run: list[Goal]) -> list[list[Task]]:
        """One option per goal of a run, modules that can be picked straight away first."""
        ranked = sorted(run, key=partial(self._pickable_later, state))
        return [[("move", g.module, g.cell, g.rot), ("process_goal",)] for g in ranked]

    def _later_goal_moves(
        self, state: WorldState, runs: list[list[Goal]], back: list[list[Task]]
    ) -> Iterator[list[Task]]:
        """The options after the first run's, when backtracking asks for them (in the state
        `m_process_goal` saw): the other runs' goals, then the move back."""
        for run in runs:
            yield from self._goal_moves(state, run)
        yield from back

    def _move_one_back(self, state: WorldState) -> list[list[Task]]:
        """The last resort: a displaced non-goal module may be the support a goal is
        missing, so put one back (if its home is free) and carry on."""
        for m in state.moved:
            if m not in self.ctx.goals and state.home[m][0] not in state.occupant:
                return [[("move_back", m), ("process_goal",)]]
        return []

    def _put_down_held(self, state: WorldState, held: str) -> Decomposition:
        """Planning can start with a module in the gripper (a replan after a failed
        operator): take it to its goal, or release it where it stands if that is its goal
        or home, or put it back home, or somewhere; then carry on."""
        goal = self.ctx.goals.get(held)
        here = (state.cell_of[held], state.rot_of[held])
        choices: list[list[Task]] = []
        if (goal is not None and here == (goal.cell, goal.rot)) or (
            goal is None and here == state.home[held]
        ):
            choices.append([*release(state, held), ("process_goal",)])
        if goal is not None:
            choices.append([("move", held, goal.cell, goal.rot), ("process_goal",)])
        else:
            cell, rot = state.home[held]
            if state.occupant.get(cell, held) == held and here != state.home[held]:
                choices.append([*unlock_all(state, held), ("place_m", held, cell, rot),
                                ("process_goal",)])  # fmt: skip
        choices.append(
            [*unlock_all(state, held), ("place_somewhere", held, (), ()), ("process_goal",)]
        )
        return Options(tuple(choices))

    def m_restore(self, state: WorldState, skipped: tuple[str, ...]) -> Decomposition:
        """Put displaced non-goal modules back home when that needs no further clearing;
        a module that cannot go straight back stays where it is."""
        for m in state.moved:
            if (
                m in self.ctx.goals
                or m in skipped
                or ((state.cell_of[m], state.rot_of[m]) == state.home[m])
            ):
                continue
            return Options(([("move_back", m), ("restore", skipped)], [("restore", (*skipped, m))]))
        return []
