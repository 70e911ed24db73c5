"""The OOS planning domain (paper section 6): operators, methods, heuristics, planner API."""

from oos.executive.domain.kinematics import CachedKinematics, Kinematics, SymbolicKinematics, Target
from oos.executive.domain.planner import (
    PLAN_SCHEMA,
    PlanOutcome,
    plan_document,
    plan_goals,
    plan_scenario,
    step_json,
    steps_json,
)

__all__ = [
    "PLAN_SCHEMA",
    "CachedKinematics",
    "Kinematics",
    "PlanOutcome",
    "SymbolicKinematics",
    "Target",
    "plan_document",
    "plan_goals",
    "plan_scenario",
    "step_json",
    "steps_json",
]
