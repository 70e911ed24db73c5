"""The OOS planner on the paper's scenarios: valid plans, no wasted work, speed, failures."""

from __future__ import annotations

import json
import random
from typing import Any

import pytest
from exec_helpers import assert_valid_plan, ops, plan_doc
from fake_kinematics import FakeKinematics

from oos.executive.domain import PLAN_SCHEMA, plan_document, plan_goals, step_json, steps_json
from oos.executive.htn import Step
from oos.executive.scenario import Goal, exchange_scenario, parse_scenario, stack_scenario
from oos.executive.world import ServicerPose, check_invariants
from oos.sim.oracle import wasted_work


@pytest.mark.parametrize("n", [10, 12, 14, 16, 20])
@pytest.mark.parametrize("k", [1, 3, 6, 9])
@pytest.mark.parametrize("reverse", [False, True])
def test_paper_stack_scenarios_plan_and_validate(n: int, k: int, reverse: bool) -> None:
    doc = stack_scenario(n, k, reverse)
    steps = assert_valid_plan(doc, plan_doc(doc))
    picks = [s["module"] for s in ops(steps, "pick")]
    # Forward: each module once. Reversed: every module but the first placed goes to a
    # temporary cell first, which is the least any plan can do.
    assert len(picks) == (k if not reverse else 2 * k - 1)
    assert set(picks) == {f"M{n - 1 - i}" for i in range(k)}
    assert wasted_work(doc, steps) == []


def test_forward_plan_alternates_pick_and_place() -> None:
    doc = stack_scenario(10, 3)
    steps = assert_valid_plan(doc, plan_doc(doc))
    seq = [s["op"] for s in steps if s["op"] in ("pick", "place")]
    assert seq == ["pick", "place"] * 3
    # The gripper opens only after the placed module is locked to its neighbour.
    for i, s in enumerate(steps):
        if s["op"] == "place":
            assert steps[i + 1]["op"] == "lock"
            assert steps[i + 2] == {
                "op": "unlock",
                "a": ["worker", "tool"],
                "b": [s["module"], steps[i + 2]["b"][1]],
            }


def test_no_pick_of_modules_already_at_goal() -> None:
    doc = stack_scenario(10, 3)
    doc["goal"].insert(0, {"module": "M4", "cell": [4, 0, 0], "orientation": [0, 0, 0]})
    steps = assert_valid_plan(doc, plan_doc(doc))
    assert "M4" not in [s["module"] for s in ops(steps, "pick")]


def test_exchange_moves_a_neighbour_away_and_back() -> None:
    doc = exchange_scenario()
    steps = assert_valid_plan(doc, plan_doc(doc))
    picks = [s["module"] for s in ops(steps, "pick")]
    assert picks.count("M4") == 1 and picks.count("S1") == 1
    helpers = [m for m in picks if m not in ("M4", "S1")]
    assert len(helpers) == 2 and helpers[0] == helpers[1]  # moved away, then put back
    final = parse_scenario(doc)
    plan_goals(final.state, final.goals, FakeKinematics())
    assert final.state.cell_of[helpers[0]] == final.state.home[helpers[0]][0]
    assert check_invariants(final.state) == []


def test_json_document_has_the_design_form() -> None:
    doc = stack_scenario(10, 1)
    out = plan_doc(doc)
    j = json.loads(json.dumps(plan_document(doc["name"], out)))
    assert j["schema"] == PLAN_SCHEMA
    assert j["scenario"] == "stack-10-move-1"
    assert set(j["planner"]) == {"time_ms", "expansions", "motion_ms"}
    kinds = [s["op"] for s in j["steps"]]
    assert kinds == ["position_servicer", "pick", "unlock", "position_servicer", "place",
                     "lock", "unlock"]  # fmt: skip
    pick = j["steps"][1]
    assert set(pick) == {"op", "arm", "module", "face", "joints"} and len(pick["joints"]) == 7
    place = j["steps"][4]
    assert set(place) == {"op", "arm", "module", "cell", "orientation", "joints"}
    assert set(j["steps"][0]["pose"]) == {"cell", "offset", "orientation"}


def test_planning_is_deterministic() -> None:
    doc = stack_scenario(12, 6, True)
    assert plan_doc(doc).steps == plan_doc(doc).steps


@pytest.mark.parametrize("reverse", [False, True])
def test_work_does_not_grow_with_the_satellite(reverse: bool) -> None:
    """The same search on a stack 10 times longer: planning work depends on what moves,
    not on the client's size (bench/paper_tables.py measures the time)."""

    def shape(n: int) -> tuple[int, list[str]]:
        sc = parse_scenario(stack_scenario(n, 6, reverse))
        out = plan_goals(sc.state, sc.goals, FakeKinematics())
        assert out.ok and out.steps is not None
        return out.expansions, [s["op"] for s in out.steps]

    # N = 10 is short enough for one servicer pose to serve both ends now and then, so the
    # sizes compared are both long: the work must be the same, step for step.
    assert shape(100) == shape(1000)


def test_a_hanging_chain_longer_than_the_deepest_pass_is_cleared_from_its_free_end() -> None:
    """Reversed k = 14 puts 13 modules on a chain hanging from the first goal module,
    deeper than the deepest obstacle-chain pass (12): clearing from the free end needs
    one level only, and the plan is still the shortest (2k - 1 picks)."""
    n, k = 30, 14
    doc = stack_scenario(n, k, True)
    steps = assert_valid_plan(doc, plan_doc(doc))
    picks = [s["module"] for s in ops(steps, "pick")]
    assert len(picks) == 2 * k - 1
    assert picks[: k - 1] == [f"M{n - 1 - i}" for i in range(k - 1)]  # the free end first
    assert wasted_work(doc, steps) == []


def test_anchor_goal_gives_no_plan_with_reason() -> None:
    sc = parse_scenario(stack_scenario(6, 1))
    out = plan_goals(sc.state, (Goal("M0", (-1, 0, 0), 0),), FakeKinematics())
    assert not out.ok and out.failure is not None and "anchor" in out.failure


def test_goal_in_front_of_payload_gives_no_plan_with_reason() -> None:
    doc = stack_scenario(6, 1)
    doc["modules"][2]["payload"] = {"+z": "antenna"}
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, (Goal("M5", (2, 0, 1), 0),), FakeKinematics())
    assert not out.ok and out.failure is not None
    assert "payload 'antenna' of M2" in out.failure


def test_unreachable_goal_explains_the_blocking_precondition() -> None:
    # M5 cannot go to a cell with nothing to lock to: the planner says so.
    sc = parse_scenario(stack_scenario(6, 1))
    out = plan_goals(sc.state, (Goal("M5", (2, 5, 0), 0),), FakeKinematics())
    assert not out.ok and out.failure is not None
    assert "nothing to lock to" in out.failure or "no interface to lock to" in out.failure
    assert out.failure_path and out.failure_path[0] == "process_goal()"


def test_exchange_plan_has_no_wasted_work() -> None:
    doc = exchange_scenario()
    steps = assert_valid_plan(doc, plan_doc(doc))
    assert wasted_work(doc, steps) == []


def test_workspace_queries_are_cached() -> None:
    from oos.executive.domain import CachedKinematics

    fake = FakeKinematics()
    kin = CachedKinematics(fake)
    targets = (((3, 0, 0), 2),)
    assert kin.poses_reaching(targets) == kin.poses_reaching(targets)
    pose = kin.poses_reaching(targets)[0]
    assert kin.reaches(pose, (3, 0, 0), 2) and kin.reaches(pose, (3, 0, 0), 2)
    assert fake.calls["poses_reaching"] == 1 and fake.calls["reaches"] == 1


def test_servicer_start_inside_the_client_is_refused() -> None:
    doc = stack_scenario(6, 1)
    doc["servicer"] = {"cell": [2, 0, 0], "offset": [0, 0, 0], "orientation": 0}
    out = plan_doc(doc)
    assert not out.ok and out.failure is not None and "servicer start pose" in out.failure


@pytest.mark.parametrize("goal_module", ["M9", "M8"])
def test_replanning_with_a_module_in_the_gripper(goal_module: str) -> None:
    """A replan after a failed operator starts with the arm holding a module."""
    from oos.executive.domain.operators import Operators

    sc = parse_scenario(stack_scenario(10, 1))
    kin = FakeKinematics()
    ops_ = Operators(kin)
    st = sc.state
    pose = kin.poses_reaching([((9, 0, 0), 2)])[0]
    assert ops_.position_servicer(st, pose)
    assert ops_.pick(st, "worker", "M9", "+y")
    goals = (Goal(goal_module, (-1, 0, 0), 0),)
    out = plan_goals(st, goals, kin)
    assert out.ok, out.failure
    assert st.taken() is None and check_invariants(st) == []
    assert st.cell_of[goal_module] == (-1, 0, 0)
    if goal_module == "M8":  # M9 was not in the goal: it is put down first
        assert out.steps is not None and out.steps[0]["op"] in ("unlock", "position_servicer")


def test_symbolic_replay_accepts_a_plan_and_names_the_first_broken_step() -> None:
    from oos.executive.domain import SymbolicKinematics
    from oos.executive.domain.steps import replay_symbolic

    doc = stack_scenario(10, 3, True)
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, sc.goals, SymbolicKinematics())
    assert out.steps is not None
    assert not any(s["op"] == "position_servicer" for s in out.steps)  # every face reachable
    assert replay_symbolic(doc, out.steps) == []
    broken = [s for s in out.steps if s["op"] != "unlock"]  # never open a lock
    assert replay_symbolic(doc, broken)[0].startswith("step ")
    assert replay_symbolic(doc, out.steps[:-3]) != []  # stops short of the goals


def test_a_task_after_ranked_alternatives_follows_the_later_ones_too() -> None:
    """`_then` (clear an obstacle, then go on) keeps the alternatives an Options works out
    only on backtracking, each followed by the task."""
    from oos.executive.domain.methods import _then
    from oos.executive.htn import Failure, Options

    first = Options(([("a",)],), lambda: iter([[("b",)], [("c",)]]))
    got = _then(first, ("go",))
    assert isinstance(got, Options)
    assert got.choices == ([("a",), ("go",)],)
    assert got.more is not None
    assert list(got.more()) == [[("b",), ("go",)], [("c",), ("go",)]]
    assert _then(Options(([("a",)],)), ("go",)) == Options(([("a",), ("go",)],))
    assert _then(Failure("no"), ("go",)) == Failure("no")


def test_a_plan_rounds_its_joints_as_each_step_would() -> None:
    rng = random.Random(3)

    def joints() -> tuple[float, ...]:
        # Halfway between two 6-decimal values (where scaled rounding and round() part),
        # give or take an ulp, and anywhere.
        near_half = [(rng.randrange(-3_200_000, 3_200_000) + 0.5) / 1e6 for _ in range(4)]
        return (0.7614805, *near_half, rng.uniform(-3.2, 3.2), rng.uniform(-3.2, 3.2))

    plan = [
        Step(("position_servicer", ServicerPose((1, 2, 3), (0, 1, 0), 2))),
        Step(("pick", "worker", "M1", "+x"), (("joints", joints()),)),
        Step(("unlock", ("M1", "-x"), ("M0", "+x"))),
        Step(("place", "worker", "M1", (4, 0, 0), 5), (("joints", joints()),)),
        Step(("lock", ("M1", "-x"), ("M3", "+x"))),
    ]
    one_by_one = [step_json(s) for s in plan]
    assert steps_json(plan) == one_by_one
    for i in (1, 3):
        assert one_by_one[i]["joints"] == [round(q, 6) for q in plan[i].data[0][1]]
    # Joints of different lengths (two arms) are rounded step by step.
    ragged = [*plan, Step(("pick", "worker", "M2", "+y"), (("joints", (0.1234567,)),))]
    assert steps_json(ragged) == [*one_by_one, step_json(ragged[-1])]
    assert steps_json(ragged)[-1]["joints"] == [0.123457]


def test_a_place_refused_for_the_servicer_body_changes_nothing() -> None:
    """place checks the servicer body before it moves the module: a target that the body
    occupies (every other precondition met) is refused with the state as it was."""
    from oos.executive.domain import SymbolicKinematics
    from oos.executive.domain.operators import Operators
    from oos.executive.world.geometry import Cell

    target: Cell = (-1, 0, 0)

    class BodyAtTarget(SymbolicKinematics):
        def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
            return cell == target

        def servicer_fits(self, state: Any, pose: ServicerPose) -> bool:
            return target not in state.occupant

    st = parse_scenario(stack_scenario(10, 1)).state
    ops_ = Operators(BodyAtTarget())
    assert ops_.pick(st, "worker", "M9", "+y")
    assert ops_.unlock(st, ("M9", "-x"), ("M8", "+x"))
    before = (st.mark(), dict(st.cell_of), dict(st.occupant), dict(st.moved))
    got = ops_.place(st, "worker", "M9", target, 0)
    assert not got and "servicer body" in got.reason
    assert (st.mark(), st.cell_of, st.occupant, st.moved) == before
    assert ops_.place(st, "worker", "M9", (10, 0, 0), 0)  # outside the body: placed


def test_a_shallow_pass_that_runs_out_leaves_budget_to_the_deeper_ones(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A pass stopped by its share of the expansions hands on to the next, deeper pass (with
    what is left), rather than ending the search: only the last pass may spend it all. Time
    is not shared out (a plan must not depend on the machine's speed): each pass may use
    all the time left."""
    from oos.executive.domain import planner
    from oos.executive.htn import Limits, PlanResult

    budgets: list[tuple[int, int, float]] = []
    real = planner.find_plan

    def find_plan(domain: Any, state: Any, tasks: Any, limits: Limits, **kw: Any) -> Any:
        depth = planner.CHAIN_DEPTHS[len(budgets)]
        budgets.append((depth, limits.max_expansions, limits.max_seconds))
        if depth == 1:  # a shallow pass that spends all it may
            return PlanResult(None, limits.max_expansions, 1.0, None, "stopped", stopped=True)
        return real(domain, state, tasks, limits, **kw)

    monkeypatch.setattr(planner, "find_plan", find_plan)
    sc = parse_scenario(stack_scenario(10, 3))
    out = plan_goals(sc.state, sc.goals, FakeKinematics(), Limits(1000, 10.0))
    assert out.ok
    assert [d for d, _, _ in budgets] == [1, 3]
    assert 0 < budgets[0][1] < 1000 and budgets[0][2] == 10.0
    assert budgets[1][1] <= 1000 - budgets[0][1]
    assert 9.0 < budgets[1][2] < 10.0  # all the time left, not a quarter of it


def test_a_stopped_search_names_the_whole_budget() -> None:
    """When the last pass runs out, the failure names the budget over all passes, not the
    last pass's share of it."""
    from oos.executive.htn import Limits

    sc = parse_scenario(stack_scenario(10, 3))
    out = plan_goals(sc.state, sc.goals, FakeKinematics(), Limits(5, 10.0))
    assert not out.ok and out.failure is not None
    assert out.failure.startswith("search stopped after 5 expansions over all passes")


def test_a_failure_without_proof_names_the_goal_it_was_working_on() -> None:
    """A search that fails names the goal whose Move it was in, beside the last failure: M9
    cannot be picked (no pose confirms its cell), which says nothing of its goal cell."""
    from oos.executive.htn import Limits

    class PickRefused(FakeKinematics):
        def confirm(self, state: Any, pose: Any, cell: Any, face: int, held: Any) -> Any:
            if cell == (9, 0, 0) and held is None:
                return None
            return super().confirm(state, pose, cell, face, held)

    sc = parse_scenario(stack_scenario(10, 3))
    out = plan_goals(sc.state, sc.goals, PickRefused(), Limits(20_000, 10.0))
    assert out.failure is not None and out.failure.startswith("no servicer pose found for")
    assert out.failure.endswith("(working on goal M9 at [-1, 0, 0])")


def test_a_failure_naming_its_goal_cell_is_not_told_it_twice() -> None:
    from oos.executive.htn import Limits

    doc = stack_scenario(10, 3)
    doc["goal"][0]["cell"] = [4, 3, 0]  # next to nothing: M9 can never lock there
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, sc.goals, FakeKinematics(), Limits(20_000, 10.0))
    assert out.failure == "move M9: no interface to lock to next to [4, 3, 0] yet"
