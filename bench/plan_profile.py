"""Where one plan's time goes, and whether its task is feasible: `random_tasks.py --profile`.

For one task it prints
- the plain planning time and outcome (as the bench times it);
- the search passes (`planner.CHAIN_DEPTHS`): expansions, time, result of each;
- per method and operator: calls, decompositions, Failures (by reason, numbers and cells
  blanked), inclusive time;
- backtracks: how many, and into which task's choice point (the task whose next
  alternative was taken);
- per kinematics query and call site (`caller<-its caller`): calls, yes / no answers, time;
- the hottest functions (cProfile, own time);
- whether the walk that made the goals is a plan with the real kinematics too: each move
  replayed with the planner's operators, from the first servicer pose (of the workspace
  model's inverse query, `poses_reaching`) that fits and confirms; the witness plan, if
  every move has one, is checked by the independent validator. A move with no pose is
  named with the counts: poses the model proposes, those where the body fits, those IK +
  collision confirm;
- for each goal, whether any servicer pose reaches a free face of its module in the goal's
  final surroundings (the walk's end state), by the same counts.

The search is observed by wrapping `plan_goals`' callees (`find_plan`, `build_domain`,
the engine's `_advance`) and the kinematics object; nothing in the planner is changed.
"""

from __future__ import annotations

import cProfile
import pstats
import re
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from exec_helpers import arm_validator_kinematics
from plan_validator import validate_plan
from random_clients import RandomTask

from oos import kin_core
from oos.executive.domain import planner
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.operators import ARM, Operators
from oos.executive.htn import Limits, engine
from oos.executive.htn.engine import Failure, Options, Step
from oos.executive.scenario.loader import parse_scenario
from oos.executive.world.geometry import FACE_NAMES, neighbour
from oos.executive.world.state import INTERFACE, WORKER_TOOL, WorldState

KinFactory = Callable[[], ArmKinematics]


def _site() -> str:
    """`caller<-its caller` of the kinematics query being counted (SearchLog's wrappers
    skipped)."""
    names: list[str] = []
    f = sys._getframe(3)
    while f is not None and len(names) < 2:
        if f.f_code.co_name != "counted":
            names.append(f.f_code.co_name)
        f = f.f_back  # type: ignore[assignment]
    return "<-".join(names)


class CountingKinematics:
    """An ArmKinematics that counts its answers per query and call site."""

    memoises_model_queries = True

    def __init__(self, inner: ArmKinematics) -> None:
        self.inner = inner
        self.edge = inner.edge
        self.arm_file = inner.arm_file
        self.stats: dict[tuple[str, str], list[float]] = defaultdict(lambda: [0, 0, 0.0])

    def _count(self, query: str, yes: bool, t0: float) -> None:
        s = self.stats[(query, _site())]
        s[0] += 1
        s[1] += yes
        s[2] += time.perf_counter() - t0

    def poses_reaching(self, targets: Sequence[Any]) -> Sequence[Any]:
        t0 = time.perf_counter()
        got = self.inner.poses_reaching(targets)
        self._count("poses_reaching", bool(got), t0)
        return got

    def reaches(self, pose: Any, cell: Any, face: int) -> bool:
        t0 = time.perf_counter()
        got = self.inner.reaches(pose, cell, face)
        self._count("reaches", got, t0)
        return got

    def confirm(self, state: Any, pose: Any, cell: Any, face: int, held: Any) -> Any:
        t0 = time.perf_counter()
        got = self.inner.confirm(state, pose, cell, face, held)
        self._count("confirm", got is not None, t0)
        return got

    def servicer_fits(self, state: Any, pose: Any) -> bool:
        t0 = time.perf_counter()
        got = self.inner.servicer_fits(state, pose)
        self._count("servicer_fits", got, t0)
        return got


def _reason(text: str) -> str:
    """A failure reason with its numbers and cells blanked, so like reasons count as one."""
    text = re.sub(r"\{[^}]*\}", "{..}", text)
    text = re.sub(r"\[[^\]]*\]", "[..]", text)
    return re.sub(r"\b[MS]\d+\b", "M#", re.sub(r"\d+(\.\d+)?", "#", text))[:90]


class SearchLog:
    """What the wrapped search reported."""

    def __init__(self) -> None:
        self.passes: list[dict[str, Any]] = []
        self.calls: dict[str, list[float]] = defaultdict(lambda: [0, 0, 0, 0.0])
        self.failures: dict[str, Counter[str]] = defaultdict(Counter)
        self.backtracks: Counter[str] = Counter()
        self.exhausted = 0

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """`fn` counted under `name`: calls, decompositions, Failures, time."""

        def counted(*args: Any) -> Any:
            t0 = time.perf_counter()
            got = fn(*args)
            s = self.calls[name]
            s[0] += 1
            s[3] += time.perf_counter() - t0
            if isinstance(got, Failure):
                s[2] += 1
                self.failures[name][_reason(got.reason)] += 1
            elif isinstance(got, Options):
                s[1] += len(got.choices)
            else:
                s[1] += 1
            return got

        counted.__name__ = fn.__name__
        return counted


def _task_of(node: Any) -> str:
    task = node.task if isinstance(node, engine.TreeNode) else node[0]
    return str(task[0]) if task else "root"


@contextmanager
def observed(log: SearchLog) -> Iterator[None]:
    """The planner's search passes, domain and backtracking wrapped to report to `log`."""
    find_plan, build_domain, advance = planner.find_plan, planner.build_domain, engine._advance

    def passes(*args: Any, **kw: Any) -> Any:
        got = find_plan(*args, **kw)
        log.passes.append(
            {
                "expansions": got.expansions,
                "ms": got.time_ms,
                "plan": got.plan is not None,
                "stopped": got.stopped,
                "failure": got.failure,
            }
        )
        return got

    def domain(ctx: Any) -> Any:
        d = build_domain(ctx)
        d.operators = {n: log.wrap(n, op) for n, op in d.operators.items()}
        d.methods = {n: [log.wrap(n, m) for m in ms] for n, ms in d.methods.items()}
        return d

    def backtrack(stack: list[Any], s: Any, state: Any) -> Any:
        before = len(stack)
        got = advance(stack, s, state)
        log.exhausted += before - len(stack)
        if got[0]:
            log.backtracks[_task_of(stack[-1].node)] += 1
        return got

    planner.find_plan, planner.build_domain, engine._advance = passes, domain, backtrack
    try:
        yield
    finally:
        planner.find_plan, planner.build_domain, engine._advance = find_plan, build_domain, advance


def _plan(task: RandomTask, kin: Any, limits: Limits | None) -> tuple[float, Any]:
    sc = parse_scenario(task.doc, f"<{task.doc['name']}>")
    t0 = time.perf_counter()
    out = planner.plan_goals(sc.state, sc.goals, kin, limits)
    return (time.perf_counter() - t0) * 1e3, out


def profile_task(
    task: RandomTask, kin: KinFactory, arm: kin_core.ArmFile, limits: Limits | None
) -> None:
    """Print the profile of one task (module doc)."""
    doc = task.doc
    ms, out = _plan(task, kin(), limits)
    print(
        f"task {doc['name']}: {len(doc['modules'])} modules, {len(task.walk)} moves, "
        f"{len(doc['goal'])} goals; {ms:.1f} ms, {out.expansions} expansions, "
        + (
            f"{sum(s['op'] == 'pick' for s in out.steps)} picks"
            if out.ok
            else f"no plan: {out.failure}"
        )
    )
    if not out.ok:
        print("  failure path: " + " > ".join(out.failure_path[-6:]))
    log = SearchLog()
    counting = CountingKinematics(kin())
    with observed(log):
        _plan(task, counting, limits)
    _print_search(log)
    _print_kinematics(counting)
    prof = cProfile.Profile()
    prof.enable()
    _plan(task, kin(), limits)
    prof.disable()
    print("\nhottest functions (cProfile, own time):")
    pstats.Stats(prof, stream=sys.stdout).sort_stats("tottime").print_stats(12)
    print("feasibility:")
    for line in walk_witness(task, kin(), arm):
        print("  " + line)
    for line in goal_surroundings(task, kin()):
        print("  " + line)


def _print_search(log: SearchLog) -> None:
    print("\nsearch passes (obstacle-chain depth, expansions, ms, result):")
    for depth, p in zip(planner.CHAIN_DEPTHS, log.passes, strict=False):
        result = "plan" if p["plan"] else ("stopped" if p["stopped"] else "failed")
        print(
            f"  depth {depth}: {p['expansions']} expansions, {p['ms']:.1f} ms, {result}"
            + ("" if p["plan"] else f": {p['failure']}")
        )
    print(
        f"\nbacktracks: {sum(log.backtracks.values())} (choice points used up: "
        f"{log.exhausted}); into the choice point of:"
    )
    for name, n in log.backtracks.most_common():
        print(f"  {name}: {n}")
    print("\nmethods and operators (calls, decompositions, failures, inclusive ms):")
    for name, (calls, subs, fails, secs) in sorted(log.calls.items(), key=lambda kv: -kv[1][3]):
        print(
            f"  {name}: {calls:.0f} calls, {subs:.0f} decompositions, {fails:.0f} failures, "
            f"{secs * 1e3:.1f} ms"
        )
        for reason, n in log.failures[name].most_common(4):
            print(f"      {n} x {reason}")


def _print_kinematics(k: CountingKinematics) -> None:
    print("\nkinematics (query at call site: calls, yes, no, ms):")
    for (query, site), (calls, yes, secs) in sorted(k.stats.items(), key=lambda kv: -kv[1][2]):
        print(
            f"  {query} at {site}: {calls:.0f} calls, {yes:.0f} yes, {calls - yes:.0f} no, "
            f"{secs * 1e3:.1f} ms"
        )


def _pose_counts(
    kin: ArmKinematics, state: WorldState, cell: Any, face: int, held: str | None
) -> tuple[list[Any], int, int]:
    """(poses that fit and confirm, poses the model proposes, poses where the body fits)."""
    proposed = kin.poses_reaching([(cell, face)])
    good, fits = [], 0
    for p in proposed:
        if not kin.servicer_fits(state, p):
            continue
        fits += 1
        if kin.confirm(state, p, cell, face, held) is not None:
            good.append(p)
    return good, len(proposed), fits


def _faces(state: WorldState, m: str, target: Any) -> list[int]:
    """m's interface faces (local) with an empty front here and at `target` (same turn)."""
    out = []
    for local in range(6):
        if state.specs[m].faces[local] != INTERFACE:
            continue
        w = state.world_dir(m, local)
        fronts = (neighbour(state.cell_of[m], w), neighbour(target, w))
        if all(state.occupant.get(c, m) == m for c in fronts):
            out.append(local)
    return out


def walk_witness(task: RandomTask, kin: ArmKinematics, arm: kin_core.ArmFile) -> list[str]:
    """Replay the walk with the planner's operators and the real kinematics (module doc)."""
    state = parse_scenario(task.doc, "<walk>").state
    ops = Operators(kin)
    plan: list[Step] = []
    lines: list[str] = []

    def apply(task_: tuple[Any, ...]) -> bool:
        got = getattr(ops, task_[0])(state, *task_[1:])
        if isinstance(got, Failure):
            return False
        plan.append(Step(task_, got.data))
        return True

    for i, (m, target, _face) in enumerate(task.walk):
        src, rot = state.cell_of[m], state.rot_of[m]
        done = False
        notes = []
        for local in _faces(state, m, target):
            w = state.world_dir(m, local)
            picks, proposed, fits = _pose_counts(kin, state, src, w, None)
            notes.append(
                f"pick face {FACE_NAMES[local]}: {proposed} model poses, {fits} fit, "
                f"{len(picks)} confirm"
            )
            if not picks:
                continue
            mark, size = state.mark(), len(plan)
            apply(("position_servicer", picks[0]))
            apply(("pick", ARM, m, FACE_NAMES[local]))
            for a, b in state.module_locks(m):
                apply(("unlock", a, b))
            places, proposed, fits = _pose_counts(kin, state, target, w, m)
            notes.append(
                f"place {list(target)} face {FACE_NAMES[w]}: {proposed} model poses, "
                f"{fits} fit, {len(places)} confirm"
            )
            for p in places:
                if apply(("position_servicer", p)) and apply(("place", ARM, m, target, rot)):
                    done = True
                    break
            if done:
                for a, b in state.touching_interfaces(m):
                    apply(("lock", a, b))
                apply(("unlock", WORKER_TOOL, (m, FACE_NAMES[local])))
                break
            state.undo_to(mark)
            del plan[size:]
        if not done:
            lines.append(
                f"the walk is no plan with the real kinematics: move {i} ({m} "
                f"{list(src)} -> {list(target)}): " + "; ".join(notes)
            )
            return lines
    steps = planner.steps_json(plan)
    errors = validate_plan(task.doc, steps, **arm_validator_kinematics(kin, arm))
    verdict = "valid" if not errors else f"INVALID: {errors[:2]}"
    lines.append(
        f"the walk is a plan with the real kinematics ({len(steps)} steps, "
        f"{len(task.walk)} picks; independent validator: {verdict}): FEASIBLE"
    )
    return lines


def goal_surroundings(task: RandomTask, kin: ArmKinematics) -> list[str]:
    """For each goal: servicer poses reaching a free face of its module in the walk's end
    state (the goal's final surroundings), as counts."""
    final = {g["module"]: g["cell"] for g in task.doc["goal"]}
    doc = {
        **task.doc,
        "goal": [],
        "modules": [{**m, "cell": final.get(m["id"], m["cell"])} for m in task.doc["modules"]],
    }
    try:
        state = parse_scenario(doc, "<goal state>").state
    except ValueError as e:  # the servicer's start pose may overlap the goal state
        return [f"goal surroundings not checked: {e}"]
    lines = []
    for g in task.doc["goal"]:
        m = g["module"]
        cell = state.cell_of[m]
        faces = _faces(state, m, cell)
        counts = [
            (
                FACE_NAMES[state.world_dir(m, f)],
                *_pose_counts(kin, state, cell, state.world_dir(m, f), m),
            )
            for f in faces
        ]
        ok = sum(len(c[1]) for c in counts)
        detail = ", ".join(f"{f}: {len(c)}/{fit}/{prop}" for f, c, prop, fit in counts)
        lines.append(
            f"goal {m} at {list(cell)}: {ok} confirmed poses over free faces "
            f"(confirm/fit/model per face: {detail or 'no free face'})"
        )
    return lines
