"""Goal placements and the checks that make a goal impossible whatever the plan.

Shared by the scenario loader (which turns a problem into a `ScenarioError`) and the planner
(which turns it into "no plan exists" with the same reason), so the two never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from oos import msgs
from oos.executive.world.geometry import (
    FACE_NAMES,
    Cell,
    as_cell,
    neighbour,
    rot_from_rpy,
    rpy_of,
    world_face,
)
from oos.executive.world.state import INTERFACE, WorldState


@dataclass(frozen=True)
class Goal:
    """One placement the final state must have: `module` at `cell` with rotation `rot`."""

    module: str
    cell: Cell
    rot: int

    def describe(self) -> str:
        """Human form used in plans and explanations."""
        return f"{self.module} at {list(self.cell)} orientation {list(rpy_of(self.rot))}"


def goal_from_placement(p: msgs.Placement) -> Goal:
    """A placement of a ground goal (the wire form) as the planner's Goal."""
    return Goal(p.module, as_cell(p.cell), rot_from_rpy(list(p.orientation)))


def placement_message(g: Goal) -> msgs.Placement:
    """A Goal as the wire's placement (orientation in degrees)."""
    return msgs.Placement(module=g.module, cell=g.cell, orientation=rpy_of(g.rot))


def goal_problems(state: WorldState, goals: tuple[Goal, ...]) -> list[tuple[int, str, str]]:
    """`(goal index, field, message)` for every goal that no plan can reach, sorted.

    Payload fronts are judged on the final layout of the anchor and the goal modules, and on
    non-goal modules where they stand now: the planner moves a non-goal module only when it
    is in the way of a pick or place, never to clear a payload's view.
    """
    out: list[tuple[int, str, str]] = []
    seen_module: dict[str, int] = {}
    seen_cell: dict[Cell, int] = {}
    for i, g in enumerate(goals):
        if g.module not in state.specs:
            out.append((i, "module", f"unknown module {g.module!r}"))
        elif g.module in seen_module:
            out.append((i, "module", f"{g.module} already has goal[{seen_module[g.module]}]"))
        elif g.cell in seen_cell:
            out.append((i, "cell", f"cell {list(g.cell)} is also goal[{seen_cell[g.cell]}]"))
        elif g.module == state.anchor and (g.cell, g.rot) != (
            state.cell_of[g.module],
            state.rot_of[g.module],
        ):
            out.append((i, "module", f"{g.module} is the anchor and never moves"))
        else:
            seen_module[g.module] = i
            seen_cell[g.cell] = i
    if out:
        return out

    # The final layout: goal modules at their goals, the others where they stand (unless
    # a goal takes their cell). Only payload faces can conflict, so only modules with a
    # payload are visited: the check costs the goals and payloads, not the client's size.
    def final_at(cell: Cell) -> tuple[str, int] | None:
        i = seen_cell.get(cell)
        if i is not None:
            return goals[i].module, goals[i].rot
        m = state.occupant.get(cell)
        if m is None or m in seen_module:
            return None
        return m, state.rot_of[m]

    for m in state.payload_modules:
        if m in seen_module:
            g = goals[seen_module[m]]
            cell, rot = g.cell, g.rot
        else:
            cell, rot = state.cell_of[m], state.rot_of[m]
            if cell in seen_cell:
                continue
        for local, kind in enumerate(state.specs[m].faces):
            if kind == INTERFACE:
                continue
            front = neighbour(cell, world_face(rot, local))
            there = final_at(front)
            if there is None:
                continue
            other = there[0]
            blamed = seen_cell.get(front, seen_module.get(m))
            if blamed is None:
                continue
            field = "cell" if front in seen_cell else "orientation"
            out.append(
                (
                    blamed,
                    field,
                    f"cell {list(front)} ({other}) is in front of payload {kind!r} of {m} "
                    f"(face {FACE_NAMES[local]})",
                )
            )
    return sorted(set(out))
