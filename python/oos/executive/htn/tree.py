"""The decomposition tree `find_plan(keep_tree=True)` keeps, for `oos plan --explain`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from oos.executive.htn.domain import Choice, Task


@dataclass(slots=True)
class TreeNode:
    """A node of the decomposition tree that `find_plan(keep_tree=True)` keeps: the task,
    the method that expanded it, its children and its parent."""

    task: Task
    choice: Choice | None = None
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


def task_text(task: Task) -> str:
    """A task as `name(arg, ...)`, as --explain and failure paths show it."""
    return f"{task[0]}({', '.join(map(repr, task[1:]))})" if task else "root"
