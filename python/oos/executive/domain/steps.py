"""Plan steps <-> the wire's `msgs.Step`, and applying one step to a world state.

The executive advances its model with `apply_step` when the arm reports success; the arm
stub uses the same function on its ground truth to re-check and execute a command. Both
therefore judge a step by the one set of operator rules (executive.domain.operators).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import msgspec

from oos import msgs
from oos.executive.domain.kinematics import SymbolicKinematics
from oos.executive.domain.operators import Operators
from oos.executive.htn import Failure, Success
from oos.executive.scenario.loader import parse_scenario
from oos.executive.world.geometry import as_cell, rot_from_rpy
from oos.executive.world.snapshot import pose_from_message
from oos.executive.world.state import Port, WorldState


def step_message(step: dict[str, Any]) -> msgs.Step:
    """A planner step (the JSON form of docs/domain.md#files) as a typed wire step."""
    converted: msgs.Step = msgspec.convert(step, msgs.Step)
    return converted


def op_name(step: msgs.Step) -> str:
    """The `op` tag of a wire step (`pick`, `unlock`, ...), read without converting it."""
    tag = step.__struct_config__.tag
    assert isinstance(tag, str)
    return tag


def step_dict(step: msgs.Step) -> dict[str, Any]:
    """A wire step as the JSON form of docs/domain.md#files."""
    out: dict[str, Any] = msgspec.to_builtins(step)
    return out


def apply_step(ops: Operators, state: WorldState, step: msgs.Step) -> Success | Failure:
    """Checks the operator's preconditions in `state` and applies it (nothing on failure)."""
    mark = state.mark()
    if isinstance(step, msgs.PositionServicer):
        result = ops.position_servicer(state, pose_from_message(step.pose))
    elif isinstance(step, msgs.Pick):
        result = ops.pick(state, step.arm, step.module, step.face)
    elif isinstance(step, msgs.Place):
        rot = rot_from_rpy(list(step.orientation))
        result = ops.place(state, step.arm, step.module, as_cell(step.cell), rot)
    elif isinstance(step, msgs.Lock):
        result = ops.lock(state, _port(step.a), _port(step.b))
    else:
        result = ops.unlock(state, _port(step.a), _port(step.b))
    if isinstance(result, Failure):
        state.undo_to(mark)
    return result


def _port(ref: tuple[str, ...]) -> Port:
    return (ref[0], ref[1])


def replay_symbolic(doc: dict[str, Any], steps: Sequence[dict[str, Any]]) -> list[str]:
    """Replays plan steps (the JSON form of docs/domain.md#files) on the scenario `doc`
    with the operators and SymbolicKinematics (every rule but reachability), then checks
    the goal placements and an empty arm; the problems found, none for a valid plan."""
    sc = parse_scenario(doc)
    ops = Operators(SymbolicKinematics())
    for i, s in enumerate(steps):
        got = apply_step(ops, sc.state, step_message(s))
        if not got:
            return [f"step {i} {s['op']}: {getattr(got, 'reason', got)}"]
    st = sc.state
    errors = [
        f"goal not met: {g.module}"
        for g in sc.goals
        if (st.cell_of[g.module], st.rot_of[g.module]) != (g.cell, g.rot)
    ]
    return errors + ([f"the arm still holds {st.taken()}"] if st.taken() is not None else [])
