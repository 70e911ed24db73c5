"""Iterative depth-first HTN planning with backtracking over an undo log (paper 6.1).

How to call it:

    d = Domain("blocks")
    d.declare_operator("pick", op_pick)          # op(state, *args) -> Success | Failure
    d.declare_methods("move", m_move, m_move2)   # m(state, *args) -> list[Task] | Options | Failure
    result = find_plan(d, state, [("move", "a", "b")], Limits(max_expansions=10_000))

Semantics are PyHop's: the agenda is an ordered task list; the first task is expanded; an
operator applies to the state (or fails); a method returns one decomposition, tried in
declaration order. One extension: a method may return `Options`, several decompositions
tried in order, which is how heuristics hand back ranked choices (servicer poses, place
cells) for backtracking to walk through.

Why it is built this way:
- No recursion: choice points live on an explicit stack, so deep task networks cannot hit
  Python's recursion limit and limits are checked in one loop.
- No state copies: the state must offer `mark() -> int` and `undo_to(int)`; the engine
  marks before each choice and each operator and undoes on backtracking.
- One node representation: a task on the agenda is a `Node`, `(task, the node it came
  from)`, a tuple that is freed as soon as the search lets go of it. A failure path is read
  up its links. The whole decomposition tree is recorded only when asked for (`keep_tree`,
  for `oos plan --explain`) and turned into `TreeNode`s once the search ends.
- Explanations: operators and methods fail with a `Failure(reason)`; the engine keeps the
  failure that happened furthest into the plan, with the chain of tasks above it.
- Expansions (operators applied and methods asked) are counted where they happen: one per
  pass of the search loop (the task's operator applied, or its first method asked), and one
  per further method of a task that backtracking comes to (`_Search.alternatives`).
- Deterministic: no sets, no clocks in decisions (the time limit only stops the search).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

from oos.executive.htn.domain import (
    Choice,
    Domain,
    Failure,
    Method,
    Options,
    Step,
    Success,
    Task,
    Undoable,
)
from oos.executive.htn.tree import TreeNode

__all__ = ["Limits", "PlanResult", "collector_paused", "find_plan"]


@dataclass(frozen=True)
class Limits:
    """Search bounds: expansions (methods + operators tried) and wall time in seconds."""

    max_expansions: int = 200_000
    max_seconds: float = 10.0


@dataclass
class PlanResult:
    """Outcome of `find_plan`: the plan or None, effort spent, the decomposition tree (if
    kept), and why it failed."""

    plan: list[Step] | None
    expansions: int
    time_ms: float
    tree: TreeNode | None
    failure: str | None = None
    failure_path: list[Task] = field(default_factory=list)
    stopped: bool = False
    """The search hit its expansion or time limit (rather than running out of options)."""


Node = tuple[Task, "Node | None"]
"""A task where it sits in the decomposition: the task and the node of the task it came
from (None above the root). A failure path is read up these links."""

Agenda = tuple[Node, "Agenda"] | None
"""The tasks still to do, first first: a persistent linked list, so that the choice points
share its tail instead of copying it."""


@dataclass(slots=True)
class _ChoicePoint:
    """Where to come back to: the state's mark and the plan's length before the task was
    expanded, and the decompositions of it not tried yet."""

    mark: int
    plan_len: int
    node: Node
    rest: Agenda
    alternatives: Iterator[tuple[Choice, list[Task]]]


class _Search:
    """One search's bookkeeping: expansions, the plan so far, the deepest failure, and the
    decomposition tree when it is kept."""

    def __init__(self, domain: Domain, state: Undoable, keep_tree: bool) -> None:
        self.domain = domain
        self.state = state
        self.expansions = 0
        self.plan: list[Step] = []
        self.best_failure: tuple[int, str, list[Task]] | None = None
        # With keep_tree, per node expanded (by id; the node is kept alive in the entry):
        # the node, how it was expanded last and its children.
        self.kept: dict[int, tuple[Node, Choice | None, list[Node]]] | None = (
            {} if keep_tree else None
        )

    def fail(self, node: Node, reason: str) -> None:
        """Keep `reason` if no failure so far happened further into the plan."""
        depth = len(self.plan)
        if self.best_failure is None or depth > self.best_failure[0]:
            self.best_failure = (depth, reason, _path(node))

    def alternatives(
        self, node: Node, methods: Sequence[Method], first: list[Task] | Options | Failure
    ) -> Iterator[tuple[Choice, list[Task]]]:
        """The decompositions of the task at `node`, method by method in declaration order:
        those in `first` (the first method's answer, asked by the search loop), then each
        further method's, that method asked (one expansion) only when the search comes to
        it, in the state it is in then."""
        yield from self.decompositions(node, methods[0], first)
        args = node[0][1:]
        for m in methods[1:]:
            self.expansions += 1
            yield from self.decompositions(node, m, m(self.state, *args))

    def decompositions(
        self, node: Node, m: Method, got: list[Task] | Options | Failure
    ) -> Iterator[tuple[Choice, list[Task]]]:
        """The decompositions in method `m`'s answer `got` about the task at `node`."""
        if isinstance(got, Failure):
            self.fail(node, got.reason)
        elif isinstance(got, Options):
            i = -1
            for i, sub in enumerate(got.choices):
                yield (m.__name__, i), sub
            if got.more is not None:
                for sub in got.more():
                    i += 1
                    yield (m.__name__, i), sub
            if i < 0:
                self.fail(node, f"{m.__name__}: no alternatives")
        else:
            yield (m.__name__, None), got

    def expand(
        self, node: Node, choice: Choice | None, subtasks: list[Task], rest: Agenda
    ) -> Agenda:
        """The agenda with `subtasks` (the expansion of `node` by `choice`) before `rest`."""
        agenda = rest
        if self.kept is None:
            for t in reversed(subtasks):
                agenda = ((t, node), agenda)
            return agenda
        children: list[Node] = [(t, node) for t in subtasks]
        self.kept[id(node)] = (node, choice, children)
        for child in reversed(children):
            agenda = (child, agenda)
        return agenda

    def tree(self, root: Node) -> TreeNode:
        """The kept decomposition tree below `root`, as TreeNodes (each node as it was
        expanded last; what backtracking dropped is not in it)."""
        assert self.kept is not None
        top = TreeNode(root[0])
        todo = [(root, top)]
        while todo:
            node, made = todo.pop()
            entry = self.kept.get(id(node))
            if entry is None or entry[0] is not node:
                continue  # never expanded: an operator, or a task not reached
            made.choice = entry[1]
            made.children = [TreeNode(c[0], parent=made) for c in entry[2]]
            todo.extend(zip(entry[2], made.children, strict=True))
        return top


def _path(node: Node) -> list[Task]:
    """Tasks from the root down to `node` (the root's own empty task left out)."""
    out: list[Task] = []
    n: Node | None = node
    while n is not None:
        out.append(n[0])
        n = n[1]
    return out[::-1][1:]


@contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused for a search, and restored after.

    A search makes hundreds of thousands of short-lived objects (agenda tuples, nodes,
    undo records) that reference counting frees at once, none of them in a reference cycle;
    the passes the collector would make every few hundred allocations find nothing. Speed:
    they cost about 1 % of a plan on average, and up to 12 % of the plan that a full pass
    falls into (callgrind, the paper's stacks). The switch is process-wide: two searches on
    two threads still plan correctly, but the first to finish turns the collector back on
    for the other.
    """
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def find_plan(
    domain: Domain,
    state: Undoable,
    tasks: Sequence[Task],
    limits: Limits | None = None,
    keep_tree: bool = False,
) -> PlanResult:
    """Plan `tasks` from `state`; on success the state is left at the plan's end state.

    On failure the state is restored to where it started. `PlanResult.failure` says which
    task failed last and why, `failure_path` the tasks above it. With `keep_tree`,
    `PlanResult.tree` is the decomposition tree (the last tried, for a failure).
    """
    limits = limits or Limits()
    t0 = time.perf_counter()
    deadline = t0 + limits.max_seconds
    s = _Search(domain, state, keep_tree)
    operators, methods_of = domain.operators, domain.methods  # (read once: the loop is hot)
    root: Node = ((), None)
    start = state.mark()
    agenda = s.expand(root, None, list(tasks), None)
    stack: list[_ChoicePoint] = []
    stopped: str | None = None
    found = True
    steps = 0
    while agenda is not None:
        steps += 1
        if s.expansions > limits.max_expansions:
            stopped = f"search stopped after {limits.max_expansions} expansions"
            break
        if steps % 64 == 0 and time.perf_counter() > deadline:
            stopped = f"search stopped after {limits.max_seconds} s"
            break
        node, rest = agenda
        task = node[0]
        name = task[0]
        op = operators.get(name)
        s.expansions += 1  # the task's operator applied, or its first method asked
        if op is not None:
            mark = state.mark()
            got = op(state, *task[1:])
            if isinstance(got, Success):
                # Step(task, data) without the named tuple's generated __new__, a Python call
                # per operator applied: 0.7-0.9 % of a Table 1-2 plan's instructions
                # (bench/plan_instructions.py), which the cells need to stay within the code
                # before the package move.
                s.plan.append(tuple.__new__(Step, (task, got.data)))
                agenda = rest
                continue
            state.undo_to(mark)
            s.fail(node, got.reason)
        else:
            try:
                methods = methods_of[name]
            except KeyError:
                raise ValueError(f"unknown task {name!r} (neither operator nor method)") from None
            method = methods[0]
            answer = method(state, *task[1:])
            if len(methods) == 1:
                if isinstance(answer, list):
                    # Speed: one decomposition from a task's only method leaves nothing to
                    # come back to, so no choice point (and no generator) is made. Every
                    # compound task of the OOS domain has one method: this saves about 3 % of
                    # a plan's instructions (callgrind, the paper's stacks).
                    agenda = s.expand(node, (method.__name__, None), answer, rest)
                    continue
                alternatives = s.decompositions(node, method, answer)
            else:
                alternatives = s.alternatives(node, methods, answer)
            # The first decomposition at once; the choice point keeps the others for
            # backtracking, which returns to the state from before the first was asked for
            # (methods only read the state, so that is the state now).
            mark = state.mark()
            first = next(alternatives, None)
            if first is not None:
                stack.append(_ChoicePoint(mark, len(s.plan), node, rest, alternatives))
                agenda = s.expand(node, first[0], first[1], rest)
                continue
        found, agenda = _backtrack(stack, s)
        if not found:
            break
    elapsed = (time.perf_counter() - t0) * 1000.0
    tree = s.tree(root) if keep_tree else None
    if found and stopped is None:
        return PlanResult(s.plan, s.expansions, elapsed, tree)
    state.undo_to(start)
    depth_reason = s.best_failure or (0, "no method applies", [])
    reason = stopped + f"; last failure: {depth_reason[1]}" if stopped else depth_reason[1]
    return PlanResult(
        None, s.expansions, elapsed, tree, reason, depth_reason[2], stopped=stopped is not None
    )


def _backtrack(stack: list[_ChoicePoint], s: _Search) -> tuple[bool, Agenda]:
    """Back to the newest choice point with a decomposition left to try: (True, the agenda
    with it), or (False, None) if there is none."""
    while stack:
        c = stack[-1]
        s.state.undo_to(c.mark)
        del s.plan[c.plan_len :]
        nxt = next(c.alternatives, None)
        if nxt is None:
            stack.pop()
            continue
        return True, s.expand(c.node, nxt[0], nxt[1], c.rest)
    return False, None
