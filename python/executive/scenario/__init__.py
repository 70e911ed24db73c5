"""Scenario files (DESIGN.md section 8): load with full validation, and write examples."""

from executive.scenario.goals import Goal, goal_problems
from executive.scenario.loader import Scenario, ScenarioError, load_scenario, parse_scenario
from executive.scenario.writer import exchange_scenario, stack_scenario, write_scenario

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
