"""Property tests: random connected clients (up to 40 modules, random payloads), goals made
by random legal moves from the start (so a plan exists); every plan must validate.
Infeasible goals by construction must give "no plan" with a specific reason. The clients
and goals come from the generator bench/random_tasks.py uses too (`random_clients`)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, TypeVar

from exec_helpers import assert_valid_plan, plan_doc
from fake_kinematics import FakeKinematics
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from random_clients import ClientSpec, Move, add_goals, grow_client

from oos.executive.domain import plan_goals
from oos.executive.domain.infeasibility import proof
from oos.executive.domain.kinematics import SymbolicKinematics
from oos.executive.htn import Limits
from oos.executive.scenario import Goal, parse_scenario
from oos.sim.oracle import World, add

T = TypeVar("T")
SETTINGS = settings(
    # Derandomized so the suite is deterministic; raise OOS_HYPOTHESIS_EXAMPLES and unset
    # OOS_HYPOTHESIS_DERANDOMIZE to explore.
    max_examples=int(os.environ.get("OOS_HYPOTHESIS_EXAMPLES", "60")),
    derandomize=os.environ.get("OOS_HYPOTHESIS_DERANDOMIZE", "1") == "1",
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


class DrawChooser:
    """The shared generator's `Chooser` over hypothesis draws (so failures shrink)."""

    def __init__(self, draw: st.DrawFn) -> None:
        self.draw = draw

    def integer(self, lo: int, hi: int) -> int:
        return self.draw(st.integers(lo, hi))

    def choice(self, options: Sequence[T]) -> T:
        return self.draw(st.sampled_from(options))

    def permutation(self, items: Sequence[T]) -> list[T]:
        return self.draw(st.permutations(items))


@st.composite
def clients(draw: st.DrawFn, max_modules: int = 40) -> dict[str, Any]:
    """A random connected client of 3..max_modules modules (unbounded layers, a payload
    face on a quarter of them), no goals."""
    n = draw(st.integers(3, max_modules))
    return grow_client(DrawChooser(draw), ClientSpec(n, layers=None, payload_one_in=4))


LAST_WALK: list[Move] = []
"""The random moves behind the last generated goal (to debug a planner failure)."""


@st.composite
def solvable(draw: st.DrawFn) -> dict[str, Any]:
    """A client with goals from 1..6 random legal moves (so a plan exists)."""
    doc = draw(clients())
    LAST_WALK[:] = add_goals(DrawChooser(draw), doc, draw(st.integers(1, 6)))
    return doc


@SETTINGS
@given(solvable())
def test_goals_reached_by_legal_moves_are_planned_and_validate(doc: dict[str, Any]) -> None:
    out = plan_doc(doc, Limits(max_expansions=20_000, max_seconds=5.0))
    assert_valid_plan(doc, out)


@st.composite
def large_solvable(draw: st.DrawFn) -> dict[str, Any]:
    """bench/random_tasks.py's kind of task at a size a test can afford: 100..300 modules
    within five layers, a payload face on about 8 % of them, spares docked, 3..9 moves."""
    n = draw(st.sampled_from([100, 200, 300]))
    ch = DrawChooser(draw)
    doc = grow_client(ch, ClientSpec(n, layers=5, spares=1 + n // 200, payload_one_in=12))
    LAST_WALK[:] = add_goals(ch, doc, draw(st.integers(3, 9)))
    return doc


@settings(SETTINGS, max_examples=int(os.environ.get("OOS_HYPOTHESIS_LARGE_EXAMPLES", "6")))
@given(large_solvable())
def test_large_clients_are_planned_and_validate(doc: dict[str, Any]) -> None:
    """The same property on clients of a few hundred modules (the fake kinematics: the
    real arm's tasks are bench/random_tasks.py's)."""
    out = plan_doc(doc, Limits(max_expansions=20_000, max_seconds=10.0))
    assert_valid_plan(doc, out)


@SETTINGS
@given(clients(max_modules=25), st.data())
def test_moving_the_anchor_is_infeasible(doc: dict[str, Any], data: st.DataObject) -> None:
    sc = parse_scenario(doc)
    cell = data.draw(st.sampled_from([(0, 0, 5), (9, 9, 9), (-3, 0, 0)]))
    from fake_kinematics import FakeKinematics

    out = plan_goals(sc.state, (Goal("M0", cell, 0),), FakeKinematics())
    assert not out.ok and out.failure is not None and "anchor" in out.failure


@SETTINGS
@given(clients(max_modules=25), st.data())
def test_goal_in_front_of_a_payload_is_infeasible(doc: dict[str, Any], data: st.DataObject) -> None:
    from fake_kinematics import FakeKinematics

    w = World(doc)
    fronts = sorted((add(w.at[m], w.world(m, f)), m) for m in w.at for f in w.payload[m])
    movers = sorted(m for m in w.at if m != "M0")
    if not fronts or not movers:
        return
    cell, owner = data.draw(st.sampled_from(fronts))
    mover = data.draw(st.sampled_from([m for m in movers if m != owner] or movers))
    if mover == owner:
        return
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, (Goal(mover, cell, sc.state.rot_of[mover]),), FakeKinematics())
    assert not out.ok and out.failure is not None
    facing = {m for c, m in fronts if c == cell}
    assert "payload" in out.failure and any(f"of {m} " in out.failure for m in facing)


@st.composite
def any_solvable(draw: st.DrawFn) -> dict[str, Any]:
    """The property tests' clients (3..40 modules, unbounded layers) or bench/random_tasks.py's
    kind (100 or 300 modules within five layers), goals from 1..9 legal moves."""
    ch = DrawChooser(draw)
    if draw(st.booleans()):
        n = draw(st.integers(3, 40))
        doc = grow_client(ch, ClientSpec(n, layers=None, payload_one_in=4))
    else:
        n = draw(st.sampled_from([100, 300]))
        doc = grow_client(ch, ClientSpec(n, layers=5, spares=1 + n // 200, payload_one_in=12))
    add_goals(ch, doc, draw(st.integers(1, 9)))
    return doc


@SETTINGS
@given(any_solvable())
def test_no_proof_refuses_goals_reached_by_legal_moves(doc: dict[str, Any]) -> None:
    """Sound on the symbolic rules: a task made by legal moves has a plan, so no proof may
    fire (with the geometric stand-in and with the symbolic kinematics)."""
    for kin in (FakeKinematics(), SymbolicKinematics()):
        sc = parse_scenario(doc)
        assert proof(sc.state, sc.goals, kin) is None
