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

from arm_witness import feasibility, goal_surroundings
from random_clients import RandomTask

from oos import kin_core
from oos.executive.domain import methods, planner
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.htn import Failure, Limits, Options, engine
from oos.executive.scenario.loader import parse_scenario
from oos.executive.world.geometry import FACE_NAMES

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
        self.totals: Counter[str] = Counter()

    def _count(self, query: str, yes: bool, t0: float) -> None:
        self.totals[query] += 1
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

    def fitting(self, state: Any, poses: Sequence[Any]) -> Iterator[Any]:
        """The inner batch body check, each pose it gives (or its end) counted and timed
        as one `fitting` answer."""
        stream = self.inner.fitting(state, poses)
        while True:
            t0 = time.perf_counter()
            got = next(stream, None)
            self._count("fitting", got is not None, t0)
            if got is None:
                return
            yield got

    def body_occupies(self, pose: Any, cell: Any) -> bool:
        return bool(self.inner.body_occupies(pose, cell))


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
        self.scans: list[dict[str, Any]] = []
        self.unobserved: list[str] = []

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


SCENE_REACH = 4
"""Cells on each axis around a target whose occupants count as its scene (the arm's reach
is about two cells, its servicer body one more)."""


def _scene_near(state: Any, targets: Any) -> tuple[Any, ...]:
    """The occupied cells (and who is in them) within SCENE_REACH of the first target: what
    a failing Get Servicer Position depends on, as a key."""
    (x, y, z), _ = targets[0]
    n = SCENE_REACH
    occ = state.occupant
    return tuple(
        (c, occ[c])
        for i in range(x - n, x + n + 1)
        for j in range(y - n, y + n + 1)
        for k in range(z - n, z + n + 1)
        if (c := (i, j, k)) in occ
    )


def _task_of(node: Any) -> str:
    task = node.task if hasattr(node, "task") else node[0]
    return str(task[0]) if task else "root"


BACKTRACK = ("_backtrack", "_advance")
"""The engine's backtracking function, by the names it has had: (stack, ...) -> (found,
agenda), the choice point used left on top of the stack."""


@contextmanager
def observed(log: SearchLog) -> Iterator[None]:
    """The planner's search passes, domain, backtracking and Get Servicer Position wrapped
    to report to `log` (what the code no longer has under these names goes unobserved)."""

    def scan(positions: Callable[..., Iterator[Any]]) -> Callable[..., Iterator[Any]]:
        def counted_scan(state: Any, kin: Any, targets: Any, held: Any) -> Iterator[Any]:
            """Get Servicer Position, timed and counted per call (per pose asked for)."""
            rec = {"targets": targets, "held": held, "poses": 0, "ms": 0.0, "fits": 0,
                   "confirms": 0}  # fmt: skip
            log.scans.append(rec)
            poses = positions(state, kin, targets, held)
            while True:
                before = dict(kin.totals)
                t0 = time.perf_counter()
                p = next(poses, None)
                rec["ms"] += (time.perf_counter() - t0) * 1e3
                for query in ("servicer_fits", "fitting"):
                    rec["fits"] += kin.totals[query] - before.get(query, 0)
                rec["confirms"] += kin.totals["confirm"] - before.get("confirm", 0)
                if p is None:
                    if rec["poses"] == 0:
                        rec["scene"] = _scene_near(state, targets)
                    return
                rec["poses"] += 1
                yield p

        return counted_scan

    def passes(find_plan: Callable[..., Any]) -> Callable[..., Any]:
        def counted_pass(*args: Any, **kw: Any) -> Any:
            got = find_plan(*args, **kw)
            log.passes.append({"expansions": got.expansions, "ms": got.time_ms,
                               "plan": got.plan is not None, "stopped": got.stopped,
                               "failure": got.failure})  # fmt: skip
            return got

        return counted_pass

    def domain(build_domain: Callable[..., Any]) -> Callable[..., Any]:
        def counted_domain(ctx: Any) -> Any:
            d = build_domain(ctx)
            d.operators = {n: log.wrap(n, op) for n, op in d.operators.items()}
            d.methods = {n: [log.wrap(n, m) for m in ms] for n, ms in d.methods.items()}
            return d

        return counted_domain

    def backtrack(advance: Callable[..., Any]) -> Callable[..., Any]:
        def counted_backtrack(stack: list[Any], *args: Any) -> Any:
            before = len(stack)
            got = advance(stack, *args)
            log.exhausted += before - len(stack)
            if got[0]:
                log.backtracks[_task_of(stack[-1].node)] += 1
            return got

        return counted_backtrack

    patches = [(planner, "find_plan", passes), (planner, "build_domain", domain),
               (methods, "servicer_positions", scan)]  # fmt: skip
    patches += [(engine, name, backtrack) for name in BACKTRACK if hasattr(engine, name)][:1]
    saved = []
    for module, name, wrapper in patches:
        if hasattr(module, name):
            saved.append((module, name, getattr(module, name)))
            setattr(module, name, wrapper(getattr(module, name)))
        else:
            log.unobserved.append(f"{module.__name__}.{name}")
    try:
        yield
    finally:
        for module, name, original in saved:
            setattr(module, name, original)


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
    print(f"  is the walk a plan with the real arm? {feasibility(task, kin, arm, validate=True)}")
    for line in goal_surroundings(task, kin()):
        print("  " + line)


def _print_search(log: SearchLog) -> None:
    if log.unobserved:
        print(f"\n(not observed, not found in the code: {', '.join(log.unobserved)})")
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
    empty = [r for r in log.scans if r["poses"] == 0]
    print(
        f"\nGet Servicer Position: {len(log.scans)} calls, {sum(r['ms'] for r in log.scans):.1f}"
        f" ms; {len(empty)} found no pose, in {sum(r['ms'] for r in empty):.1f} ms "
        f"({sum(r['fits'] for r in empty)} body-fit answers, {sum(r['confirms'] for r in empty)} "
        "IK + collision checks); the costliest:"
    )
    distinct = {(_frozen(r["targets"]), r["held"]) for r in empty}
    scenes = {(_frozen(r["targets"]), r["held"], r["scene"]) for r in empty}
    print(
        f"  the {len(empty)} without a pose: {len(distinct)} distinct (targets, held), "
        f"{len(scenes)} distinct with the scene within {SCENE_REACH} cells of the target"
    )
    for r in sorted(log.scans, key=lambda r: -r["ms"])[:5]:
        targets = ", ".join(f"{FACE_NAMES[f]} at {list(c)}" for c, f in r["targets"])
        print(
            f"  {r['ms']:.1f} ms, {r['poses']} poses given, {r['fits']} body checks, "
            f"{r['confirms']} IK checks: targets {targets}, held {r['held']}"
        )
    print("\nmethods and operators (calls, decompositions, failures, inclusive ms):")
    for name, (calls, subs, fails, secs) in sorted(log.calls.items(), key=lambda kv: -kv[1][3]):
        print(
            f"  {name}: {calls:.0f} calls, {subs:.0f} decompositions, {fails:.0f} failures, "
            f"{secs * 1e3:.1f} ms"
        )
        for reason, n in log.failures[name].most_common(4):
            print(f"      {n} x {reason}")


def _frozen(targets: Sequence[Any]) -> tuple[Any, ...]:
    """A scan's targets as a set member (they may come as lists)."""
    return tuple((tuple(c), f) for c, f in targets)


def _print_kinematics(k: CountingKinematics) -> None:
    print("\nkinematics (query at call site: calls, yes, no, ms):")
    for (query, site), (calls, yes, secs) in sorted(k.stats.items(), key=lambda kv: -kv[1][2]):
        print(
            f"  {query} at {site}: {calls:.0f} calls, {yes:.0f} yes, {calls - yes:.0f} no, "
            f"{secs * 1e3:.1f} ms"
        )
