"""Planner API: goals + world state + kinematics -> plan steps in the docs/domain.md#files
JSON form, or a reason why no plan exists.

The top-level task list is `[process_goal, restore]`: reach every goal placement, then put
displaced non-goal modules back where that is cheap (see docs/planner.md). With a motion
planner (`domain.motion`), every pick and place of the task plan then gets its joint path;
a step whose motion is not found is refused from its servicer pose and the task is planned
again (`MOTION_BLOCKS` times at most).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from oos.executive.domain.heuristics import PlanContext
from oos.executive.domain.infeasibility import proof
from oos.executive.domain.kinematics import Kinematics, memoised
from oos.executive.domain.methods import build_domain
from oos.executive.domain.motion import MotionBlocks, MotionPlanner, MotionStart
from oos.executive.domain.no_pose import NoPoseMemo
from oos.executive.htn import (
    Limits,
    Step,
    Task,
    TreeNode,
    collector_paused,
    find_plan,
    task_text,
)
from oos.executive.scenario.goals import Goal, goal_problems
from oos.executive.scenario.loader import Scenario
from oos.executive.world.geometry import rpy_of
from oos.executive.world.state import WorldState

PLAN_SCHEMA = "oos.plan/2"
CHAIN_DEPTHS = (1, 3, 12)
"""Iterative deepening on how far Move Somewhere may recurse: shallow passes fail fast
and make DFS try other goal orders before it digs deep obstacle chains."""
PASS_SHARES = (0.0125, 0.25, 1.0)
"""The share of the expansions left that each pass of `CHAIN_DEPTHS` may spend: a shallow
pass that cannot finish must not use up the budget of the deeper passes that may (the last
pass gets all that is left). Expansions only, not time: a pass cut by a share of the time
would end at another point on a slower machine, and the plan (and so a replay) would depend
on the machine's speed. The time limit binds only the whole search. The first share, 2,500
of the default 200,000 expansions, is above what any cell of the paper's tables (at most
1,582) or any of 200 seeded random tasks (1,622) spends at depth 1, and cuts the depth-1
pass that is stuck at its chain bound four times sooner than 5 % did."""
INFEASIBLE = "infeasible: "
"""How a failure proved by `infeasibility.proof` begins (no plan exists at all)."""
MOTION_BLOCKS = 40
"""Most steps refused for their motion before a plan with motion gives up."""


@dataclass
class PlanOutcome:
    """A plan (`steps`, JSON-ready dicts) or `failure`; effort, and the decomposition tree
    if it was asked for."""

    steps: list[dict[str, Any]] | None
    time_ms: float
    expansions: int
    failure: str | None = None
    failure_path: list[str] = field(default_factory=list)
    tree: TreeNode | None = None
    motion_ms: float = 0.0
    """Time spent planning arm motion (task plans planned again included in `time_ms`)."""
    motion_blocks: list[str] = field(default_factory=list)
    """The steps refused for their motion, with why, in the order found."""

    @property
    def ok(self) -> bool:
        """True if a plan was found."""
        return self.steps is not None


_WITH_JOINTS = ("pick", "place")


def step_json(step: Step, joints: list[float] | None = None) -> dict[str, Any]:
    """One plan step in the JSON form of docs/domain.md#files (`pick`/`place` carry
    `joints`: the step's own, rounded to 6 decimals by `_round6`, unless the caller has
    rounded them already)."""
    task = step.task
    name = task[0]
    if name == "position_servicer":
        return {"op": name, "pose": task[1].to_json()}
    if name in _WITH_JOINTS and joints is None:
        joints = _round6(np.array([_joints(step)], dtype=float))[0]
    if name == "pick":
        _, arm, module, face = task
        return {"op": name, "arm": arm, "module": module, "face": face, "joints": joints}
    if name == "place":
        _, arm, module, cell, rot = task
        return {"op": name, "arm": arm, "module": module, "cell": list(cell),
                "orientation": list(rpy_of(rot)), "joints": joints}  # fmt: skip
    _, a, b = task
    return {"op": name, "a": list(a), "b": list(b)}


def steps_json(plan: Sequence[Step]) -> list[dict[str, Any]]:
    """`step_json` of every step of a plan, the joints of all its picks and places rounded
    together (one `round` per joint was a thirtieth of a plan's time): `_round6`."""
    raw = [_joints(s) for s in plan if s.task[0] in _WITH_JOINTS]
    if not raw or len({len(q) for q in raw}) != 1:
        return [step_json(s) for s in plan]
    rounded = iter(_round6(np.array(raw, dtype=float)))
    return [step_json(s, next(rounded) if s.task[0] in _WITH_JOINTS else None) for s in plan]


def _round6(q: NDArray[np.float64]) -> list[list[float]]:
    """`round(x, 6)` of every entry of a 2-D array, as lists, in a few numpy calls.

    numpy rounds `x * 1e6` and divides; `round` rounds the exact decimal. The two differ
    only where `x * 1e6` lies within its rounding error (under 1e-9 for joint angles) of a
    half, so entries within 1e-6 of a half are rounded by `round` itself: the result is
    `round`'s everywhere."""
    scaled = q * 1e6
    out = np.round(q, 6)
    for i, j in zip(*np.nonzero(np.abs(scaled - np.floor(scaled) - 0.5) < 1e-6), strict=True):
        out[i, j] = round(float(q[i, j]), 6)
    rows: list[list[float]] = out.tolist()
    return rows


def _joints(step: Step) -> Sequence[float]:
    """The step's joint configuration (its `joints` data), radians."""
    for key, joints in step.data:
        if key == "joints":
            return joints  # type: ignore[no-any-return]
    raise ValueError(f"{task_text(step.task)}: the step carries no joints")


def plan_goals(
    state: WorldState,
    goals: tuple[Goal, ...],
    kin: Kinematics,
    limits: Limits | None = None,
    max_options: int = 4,
    explain: bool = False,
    motion: MotionPlanner | None = None,
    joints: Sequence[float] | None = None,
) -> PlanOutcome:
    """Plan from `state` (left at the plan's final state on success) to `goals`; with
    `explain`, the outcome keeps the decomposition tree (`oos plan --explain`). With
    `motion`, every step gets its arm path, the arm starting at `joints` (default: stowed).

    Goals no plan can reach (the anchor moved, a goal cell in front of a payload, two goals
    in one cell) give a failure at once, with the same reason the scenario loader gives;
    so does a servicer start pose that overlaps a module. The search runs in passes of
    growing obstacle-chain depth (`CHAIN_DEPTHS`) sharing one expansion and time budget,
    each pass allowed its share (`PASS_SHARES`) of the expansions left.
    """
    if motion is not None:
        return _plan_with_motion(state, goals, kin, limits, max_options, explain, motion, joints)
    return _plan_task(state, goals, kin, limits, max_options, explain)


def _plan_with_motion(
    state: WorldState,
    goals: tuple[Goal, ...],
    kin: Kinematics,
    limits: Limits | None,
    max_options: int,
    explain: bool,
    motion: MotionPlanner,
    joints: Sequence[float] | None,
) -> PlanOutcome:
    """The task plan, then its motions; a step without a motion is refused from its pose
    (`MotionBlocks`) and the task planned again from the same start."""
    q0 = motion.stow if joints is None or len(joints) != motion.arm.dof else np.array(joints)
    start = MotionStart.of(state, np.array(q0, dtype=float))
    blocks = MotionBlocks(kin)
    mark = state.mark()
    spent, elapsed, motion_ms, why = 0, 0.0, 0.0, list[str]()
    while True:
        outcome = _plan_task(state, goals, blocks, limits, max_options, explain)
        spent, elapsed = spent + outcome.expansions, elapsed + outcome.time_ms
        outcome.expansions, outcome.time_ms, outcome.motion_blocks = spent, elapsed, why
        if outcome.steps is None:
            if why and outcome.failure is not None:
                outcome.failure += f"; refused for their motion: {'; '.join(why)}"
            outcome.motion_ms = motion_ms
            return outcome
        t0 = time.perf_counter()
        got = motion.paths(start, outcome.steps)
        motion_ms += (time.perf_counter() - t0) * 1e3
        outcome.motion_ms = motion_ms
        if isinstance(got, list):
            outcome.steps = got
            return outcome
        why.append(got.reason)
        if got.question is None or got.question in blocks.blocked or len(why) > MOTION_BLOCKS:
            outcome.steps, outcome.failure = None, f"no collision-free arm motion: {got.reason}"
            return outcome
        blocks.blocked.add(got.question)
        state.undo_to(mark)


def _plan_task(
    state: WorldState,
    goals: tuple[Goal, ...],
    kin: Kinematics,
    limits: Limits | None,
    max_options: int,
    explain: bool,
) -> PlanOutcome:
    """The task plan alone (`plan_goals` without motion)."""
    problems = goal_problems(state, goals)
    if problems:
        i, fieldname, msg = problems[0]
        return PlanOutcome(None, 0.0, 0, f"goal[{i}] {fieldname}: {msg}")
    limits = limits or Limits()
    cached = memoised(kin)
    if not cached.servicer_fits(state, state.pose):
        return PlanOutcome(
            None, 0.0, 0, f"servicer start pose {state.pose.to_json()} hits a module"
        )
    with collector_paused():
        spent, elapsed = 0, 0.0
        no_pose = NoPoseMemo(cached)  # shared by the passes (PlanContext.no_pose)
        for depth, share in zip(CHAIN_DEPTHS, PASS_SHARES, strict=True):
            ctx = PlanContext(cached, goals, max_options, depth, no_pose)
            left = limits.max_expansions - spent, limits.max_seconds - elapsed / 1e3
            budget = Limits(max(1, int(left[0] * share)), max(0.001, left[1]))
            tasks = [("process_goal",), ("restore", ())]
            result = find_plan(build_domain(ctx), state, tasks, budget, keep_tree=explain)
            spent += result.expansions
            elapsed += result.time_ms
            if result.plan is not None or (result.stopped and share == 1.0):
                break
            if depth == CHAIN_DEPTHS[0]:  # a plan found by the first pass needs no proof
                t0 = time.perf_counter()
                why = proof(state, goals, cached)
                elapsed += (time.perf_counter() - t0) * 1e3
                if why is not None:
                    return PlanOutcome(None, elapsed, spent, f"{INFEASIBLE}{why}")
    if result.plan is None:
        path = [task_text(t) for t in result.failure_path]
        failure = result.failure
        if result.stopped and failure is not None:  # the whole budget, not the last share
            _, sep, last = failure.partition("; ")
            which = "expansions" if "expansions" in failure.split(";")[0] else "s"
            total = limits.max_expansions if which == "expansions" else limits.max_seconds
            failure = f"search stopped after {total} {which} over all passes{sep}{last}"
        goal = _goal_worked_on(result.failure_path)
        if failure is not None and goal is not None and goal[1] not in failure:
            failure = f"{failure} (working on {goal[0]})"
        return PlanOutcome(None, elapsed, spent, failure, path, result.tree)
    steps = steps_json(result.plan)
    return PlanOutcome(steps, elapsed, spent, None, [], result.tree)


def _goal_worked_on(path: Sequence[Task]) -> tuple[str, str] | None:
    """The goal whose Move the failed task was part of (the outermost Move of the path, as
    Process Goal takes goals up), as a phrase and its cell's text: a failure without a
    proof names its goal (unless it names the goal's cell already)."""
    for task in path:
        if task[0] == "move":
            cell = str(list(task[2]))
            return f"goal {task[1]} at {cell}", cell
    return None


def plan_scenario(
    scenario: Scenario,
    kin: Kinematics,
    limits: Limits | None = None,
    explain: bool = False,
    motion: MotionPlanner | None = None,
) -> PlanOutcome:
    """`plan_goals` on a loaded scenario (its state is advanced to the plan's end)."""
    return plan_goals(scenario.state, scenario.goals, kin, limits, explain=explain, motion=motion)


def plan_document(scenario_name: str, outcome: PlanOutcome) -> dict[str, Any]:
    """The `oos plan --json` document of docs/domain.md#files."""
    return {
        "schema": PLAN_SCHEMA,
        "scenario": scenario_name,
        "planner": {
            "time_ms": round(outcome.time_ms, 3),
            "expansions": outcome.expansions,
            "motion_ms": round(outcome.motion_ms, 3),
        },
        "steps": outcome.steps or [],
    }
