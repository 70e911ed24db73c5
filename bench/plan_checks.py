"""Checks of a plan for the stack problems, independent of the planner that made it.

A pyperplan plan is checked twice: (1) replayed on the encoding's own STRIPS semantics
(`replay_strips`: each action's preconditions hold, the goal holds at the end), and (2)
translated into oos plan steps (`to_oos_steps`: pick face +z, locks and unlocks on the
touching faces) and replayed through `executive.domain.operators` with the symbolic
kinematics (`replay_oos`: the exact rules of docs/domain.md without reachability), then
the goals are checked. The oos plans are replayed through the same operators.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from pddl_encoding import GRIP, Encoding

from oos.executive.domain.steps import replay_symbolic
from oos.executive.scenario.loader import Scenario
from oos.executive.world.geometry import FACE_NAMES, neighbour


def replay_strips(enc: Encoding, plan: Sequence[str]) -> str | None:
    """Replays pyperplan's plan (action names, as `(name)`) on the encoding's own STRIPS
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
    """Replays oos steps through the operators (the rules of docs/domain.md, Operators, no
    reachability) and checks goals and an empty arm; None if the plan is valid."""
    errors = replay_symbolic(doc, steps)
    return errors[0] if errors else None
