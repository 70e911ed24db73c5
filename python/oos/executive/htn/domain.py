"""What an HTN planning domain is made of: tasks, operators, methods and their answers.

A task is a tuple `(name, *args)`. An operator `op(state, *args)` changes the state (through
its undo log) and returns `Success`, or returns `Failure(reason)` and changes nothing; a
method `m(state, *args)` returns one decomposition (a list of tasks), `Options` (several,
best first) or `Failure`. A `Domain` names them; `engine.find_plan` searches it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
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


Choice = tuple[str, int | None]
"""How a task was expanded: (method name, option index, or None for a method's only one)."""


class Step(NamedTuple):
    """One operator application in a plan."""

    task: Task
    data: tuple[tuple[str, Any], ...] = ()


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
