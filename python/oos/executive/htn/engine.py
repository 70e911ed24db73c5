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
- Explanations: operators and methods fail with a `Failure(reason)`; the engine keeps the
  failure that happened furthest into the plan, with the chain of tasks above it. The whole
  decomposition tree is kept only when asked for (`keep_tree`, for `oos plan --explain`):
  a node and its children refer to each other, so a kept tree is work for Python's cyclic
  collector once the search ends (a few per cent of a plan). Otherwise each task carries only
  its trail, `(task, the trail of the task it came from)`: a tuple, freed as soon as the
  search lets go of it, and a tenth of a TreeNode to make.
- Deterministic: no sets, no clocks in decisions (the time limit only stops the search).
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol

Task = tuple[Any, ...]
"""A task: `(name, *args)`; args must be immutable (they are shared between choices)."""


class Undoable(Protocol):
    """What the engine needs from a state."""

    def mark(self) -> int: ...
    def undo_to(self, mark: int) -> None: ...


@dataclass(frozen=True)
class Failure:
    """Why an operator or method does not apply; `reason` is a sentence for a user."""

    reason: str

    def __bool__(self) -> bool:
        return False


class Success(NamedTuple):
    """An operator applied; `data` is extra plan-step content (e.g. joint angles).

    `Success`, `Options` and `Step` are made by the hundred per plan: as immutable named
    tuples they cost a fraction of a frozen dataclass."""

    data: tuple[tuple[str, Any], ...] = ()


class Options(NamedTuple):
    """Alternative decompositions of one task, best first.

    `more`, if given, produces further alternatives after `choices`, only when the engine
    backtracks to them; it runs in the state the method saw (the engine restores it first),
    so a heuristic can defer expensive checks of candidates that may never be tried.
    """

    choices: tuple[list[Task], ...]
    more: Callable[[], Iterator[list[Task]]] | None = None


Operator = Callable[..., Success | Failure]
Method = Callable[..., "list[Task] | Options | Failure"]


class Step(NamedTuple):
    """One operator application in a plan."""

    task: Task
    data: tuple[tuple[str, Any], ...] = ()


@dataclass(slots=True)
class TreeNode:
    """A node of the decomposition tree that `find_plan(keep_tree=True)` keeps: the task,
    the method that expanded it, its children and its parent."""

    task: Task
    choice: tuple[str, int | None] | None = None  # (method name, option index), unformatted
    children: Sequence[TreeNode] = ()
    parent: TreeNode | None = None

    @property
    def method(self) -> str | None:
        """The method that expanded this node, `name` or `name#option`, or None."""
        if self.choice is None:
            return None
        name, i = self.choice
        return name if i is None else f"{name}#{i}"

    def path(self) -> list[Task]:
        """Tasks from the root down to this node."""
        out: list[Task] = []
        n: TreeNode | None = self
        while n is not None:
            out.append(n.task)
            n = n.parent
        return out[::-1][1:]

    def lines(self, indent: int = 0) -> list[str]:
        """The tree as indented text, for `--explain`."""
        via = f"   [{self.method}]" if self.method else ""
        out = [f"{'  ' * indent}{task_text(self.task)}{via}"]
        for c in self.children:
            out += c.lines(indent + 1)
        return out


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


def task_text(task: Task) -> str:
    """A task as `name(arg, ...)`, as --explain and failure paths show it."""
    return f"{task[0]}({', '.join(map(repr, task[1:]))})" if task else "root"


class Domain:
    """Operators and methods by task name; no module-global state."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.operators: dict[str, Operator] = {}
        self.methods: dict[str, list[Method]] = {}

    def declare_operator(self, name: str, op: Operator) -> None:
        """Declare the primitive task `name`; `op(state, *args)` mutates through the log."""
        if name in self.methods:
            raise ValueError(f"{name!r} is already a compound task")
        self.operators[name] = op

    def declare_methods(self, name: str, *methods: Method) -> None:
        """Declare the compound task `name` and its methods, tried in this order."""
        if name in self.operators:
            raise ValueError(f"{name!r} is already an operator")
        self.methods.setdefault(name, []).extend(methods)


_Trail = tuple[Task, "_Trail"] | None
"""A task and the trail of the task it came from, up to the root: what a failure path needs
when the tree is not kept."""
_Node = TreeNode | tuple[Task, _Trail]
"""Where a task sits in the decomposition: its TreeNode when the tree is kept, else its
trail."""

# Agenda: persistent linked list of (task, its node, the rest) so choice points share tails.
_Agenda = tuple[Task, _Node, "_Agenda"] | None


def _path(node: _Node) -> list[Task]:
    """Tasks from the root down to `node` (the root's own empty task left out)."""
    if isinstance(node, TreeNode):
        return node.path()
    out: list[Task] = []
    trail: _Trail = node
    while trail is not None:
        out.append(trail[0])
        trail = trail[1]
    return out[::-1][1:]


@dataclass
class _Choice:
    mark: int
    plan_len: int
    rest: _Agenda
    node: _Node
    alternatives: Iterator[tuple[tuple[str, int | None], list[Task]]]


class _Search:
    def __init__(self, domain: Domain, state: Undoable) -> None:
        self.domain = domain
        self.state = state
        self.expansions = 0
        self.best_failure: tuple[int, str, list[Task]] | None = None
        self.plan: list[Step] = []

    def fail(self, node: _Node, reason: str) -> None:
        depth = len(self.plan)
        if self.best_failure is None or depth > self.best_failure[0]:
            self.best_failure = (depth, reason, _path(node))

    def alternatives(
        self, task: Task, node: _Node, methods: Sequence[Method]
    ) -> Iterator[tuple[tuple[str, int | None], list[Task]]]:
        """Lazily evaluate each of `methods` in the state current when the iterator
        advances."""
        for m in methods:
            self.expansions += 1
            yield from self.answers(m, m(self.state, *task[1:]), node)

    def answers(
        self, m: Method, got: list[Task] | Options | Failure, node: _Node
    ) -> Iterator[tuple[tuple[str, int | None], list[Task]]]:
        """The decompositions of method `m`'s answer `got`, as `alternatives` yields them."""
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


@contextmanager
def collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused for a search, and restored after.

    A search makes hundreds of thousands of short-lived objects (agenda tuples, tree
    nodes, undo records) that reference counting frees at once; the passes the collector
    would make every few hundred allocations find almost nothing and cost 3-5 % of a plan.
    What it would find waits until the search ends: with `keep_tree`, the decomposition
    subtrees dropped on backtracking (a node and its children refer to each other), bounded
    by the search's expansion limit. The switch is process-wide: two searches on two
    threads still plan correctly, but the first to finish turns the collector back on for
    the other.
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
    root: _Node = TreeNode(()) if keep_tree else ((), None)
    s = _Search(domain, state)
    start = state.mark()
    agenda = _expanded(root, None, list(tasks), None)
    stack: list[_Choice] = []
    stopped: str | None = None
    found = True
    steps = 0
    # (Looked up once: the loop below runs for every task of the search.)
    operators, methods_of, plan = domain.operators, domain.methods, s.plan
    max_expansions = limits.max_expansions
    only = {
        name: (ms[0], (ms[0].__name__, None)) for name, ms in methods_of.items() if len(ms) == 1
    }
    while agenda is not None:
        steps += 1
        if s.expansions > max_expansions:
            stopped = f"search stopped after {limits.max_expansions} expansions"
            break
        if steps % 64 == 0 and time.perf_counter() > deadline:
            stopped = f"search stopped after {limits.max_seconds} s"
            break
        task, node, rest = agenda
        name = task[0]
        op = operators.get(name)
        if op is not None:
            s.expansions += 1
            mark = state.mark()
            got = op(state, *task[1:])
            if isinstance(got, Success):  # (an operator's node keeps no choice, no children)
                # Step(task, got.data), made without the named tuple's own __new__ (a Python
                # function call per operator applied)
                plan.append(tuple.__new__(Step, (task, got.data)))
                agenda = rest
                continue
            state.undo_to(mark)
            s.fail(node, got.reason)
        elif name in methods_of:
            if name in only:
                # A task's only method is asked at once: if it gives one decomposition,
                # there is nothing to come back to, so no choice point is kept.
                method, label = only[name]
                s.expansions += 1
                answer = method(state, *task[1:])
                if isinstance(answer, list):
                    agenda = _expanded(node, label, answer, rest)
                    continue
                alternatives = s.answers(method, answer, node)
            else:
                alternatives = s.alternatives(task, node, methods_of[name])
            # The first alternative at once; the choice point keeps the others for
            # backtracking, which returns to the state from before the first was asked for.
            mark = state.mark()
            first = next(alternatives, None)
            if first is not None:
                stack.append(_Choice(mark, len(plan), rest, node, alternatives))
                agenda = _expanded(node, first[0], first[1], rest)
                continue
        else:
            raise ValueError(f"unknown task {name!r} (neither operator nor method)")
        found, agenda = _advance(stack, s, state)
        if not found:
            break
    elapsed = (time.perf_counter() - t0) * 1000.0
    tree = root if isinstance(root, TreeNode) else None
    if found and stopped is None:
        return PlanResult(s.plan, s.expansions, elapsed, tree)
    state.undo_to(start)
    depth_reason = s.best_failure or (0, "no method applies", [])
    reason = stopped + f"; last failure: {depth_reason[1]}" if stopped else depth_reason[1]
    return PlanResult(
        None, s.expansions, elapsed, tree, reason, depth_reason[2], stopped=stopped is not None
    )


def _advance(stack: list[_Choice], s: _Search, state: Undoable) -> tuple[bool, _Agenda]:
    """Backtrack to the newest choice point with an untried alternative; (found, agenda)."""
    while stack:
        c = stack[-1]
        state.undo_to(c.mark)
        del s.plan[c.plan_len :]
        nxt = next(c.alternatives, None)
        if nxt is None:
            stack.pop()
            continue
        name, subtasks = nxt
        return True, _expanded(c.node, name, subtasks, c.rest)
    return False, None


def _expanded(
    node: _Node,
    choice: tuple[str, int | None] | None,
    subtasks: list[Task],
    rest: _Agenda,
) -> _Agenda:
    """`node` expanded by `choice` into `subtasks` (recorded in the tree if it is kept):
    the agenda with them before `rest`."""
    agenda = rest
    if isinstance(node, TreeNode):
        node.choice = choice
        node.children = [TreeNode(t, parent=node) for t in subtasks]
        for child in reversed(node.children):
            agenda = (child.task, child, agenda)
    else:
        for t in reversed(subtasks):
            agenda = (t, (t, node), agenda)
    return agenda
