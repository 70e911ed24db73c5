"""A small HTN engine with PyHop semantics (paper section 6.1), free of any domain.

Call it like pyhop: build a `Domain`, `declare_operator` / `declare_methods`, then
`find_plan(domain, state, tasks)`. `domain` holds what a domain is written in (tasks,
`Failure`, `Success`, `Options`, `Step`), `engine` the search, `tree` the decomposition
tree kept for `--explain`.
"""

from oos.executive.htn.domain import Domain, Failure, Options, Step, Success, Task
from oos.executive.htn.engine import Limits, PlanResult, collector_paused, find_plan
from oos.executive.htn.tree import TreeNode, task_text

__all__ = [
    "Domain",
    "Failure",
    "Limits",
    "Options",
    "PlanResult",
    "Step",
    "Success",
    "Task",
    "TreeNode",
    "collector_paused",
    "find_plan",
    "task_text",
]
