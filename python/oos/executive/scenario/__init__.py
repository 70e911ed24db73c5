"""Scenario files (docs/domain.md#files): load with full validation, and write examples."""

from oos.executive.scenario.goals import Goal, goal_problems
from oos.executive.scenario.loader import Scenario, ScenarioError, load_scenario, parse_scenario
from oos.executive.scenario.writer import exchange_scenario, stack_scenario, write_scenario

__all__ = [
    "Goal",
    "Scenario",
    "ScenarioError",
    "exchange_scenario",
    "goal_problems",
    "load_scenario",
    "parse_scenario",
    "stack_scenario",
    "write_scenario",
]
