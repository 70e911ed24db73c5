"""A small HTN engine with PyHop semantics (paper section 6.1), free of any domain.

Call it like pyhop: build a `Domain`, `declare_operator` / `declare_methods`, then
`find_plan(domain, state, tasks)`.
"""

from oos.executive.htn.engine import (
    Domain,
    Failure,
    Limits,
    Options,
    PlanResult,
    Step,
    Success,
    Task,
    TreeNode,
    find_plan,
)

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
    "find_plan",
]
