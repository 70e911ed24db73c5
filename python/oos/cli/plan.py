"""`oos plan SCENARIO [--json] [--explain]`: plan a scenario and print the plan.

Exit codes (`ExitCode`): 0 a plan was found, 2 the scenario cannot be used (the message
names the file, entry and field), 3 no plan exists (the message says why; with `--explain`
the chain of tasks down to the one that failed follows it). A message that begins
`infeasible:` is a proof that no plan exists at all (`domain.infeasibility`: a module that can
never be picked, a goal cell that can never be approached, a goal no servicer pose can serve);
any other says where the search found none. The plan document is the one of
docs/domain.md#files.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from oos.cli.exit_codes import CommandError, ExitCode

if TYPE_CHECKING:  # the planner is imported when the command runs, not for `oos --help`
    from oos.executive.domain.kinematics import Kinematics
    from oos.executive.domain.planner import PlanOutcome
    from oos.executive.htn.engine import Limits
    from oos.executive.scenario.loader import Scenario

KinematicsFactory = Callable[["Scenario"], "Kinematics"]
"""Builds the kinematics for a loaded scenario (its `arm` and grid `edge`)."""


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("plan", help="plan a scenario (exit 0 plan, 2 bad input, 3 no plan)")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true", help="the plan document (docs/domain.md#files)")
    p.add_argument("--explain", action="store_true", help="show the decomposition tree")
    p.add_argument("--db", type=Path, default=None, help="workspace cache file")
    p.add_argument(
        "--no-motion", action="store_true", help="the task plan alone, without arm paths"
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from oos.executive.domain.arm_files import kinematics_for

    def kinematics(scenario: Scenario) -> Kinematics:
        return kinematics_for(scenario, args.db)

    return plan_command(
        args.scenario, args.json, args.explain, kinematics, motion=not args.no_motion
    )


def format_plan(name: str, outcome: PlanOutcome) -> str:
    """The numbered plan listing with a one-line header."""
    from oos.msgs.plan import describe_step

    steps = outcome.steps or []
    head = (
        f"plan for {name}: {len(steps)} steps, {outcome.time_ms:.2f} ms, "
        f"{outcome.expansions} expansions"
    )
    if outcome.motion_ms:
        head += f", arm motion {outcome.motion_ms:.0f} ms"
    lines = [f"{i:4d}. {describe_step(s, op_width=18)}" for i, s in enumerate(steps, 1)]
    return "\n".join([head, *lines]) + "\n"


def plan_command(
    path: str | Path,
    json_out: bool,
    explain: bool,
    kinematics: KinematicsFactory,
    limits: Limits | None = None,
    out: TextIO | None = None,
    err: TextIO | None = None,
    motion: bool = True,
) -> int:
    """Loads, plans and prints; returns `ExitCode.OK`. With `motion` (and kinematics of a
    real arm), every step carries its arm path (`domain.motion`).

    `json_out` prints exactly the plan document on `out`. `explain` adds the decomposition
    tree (on `out`, or on `err` with `json_out`). A scenario that cannot be used raises
    `ScenarioError` (a ValueError); no plan raises `CommandError(NO_PLAN)` with the reason,
    and with `explain` the chain of tasks down to the one that failed as its detail.
    """
    from oos.executive.domain.motion import motion_for
    from oos.executive.domain.planner import plan_document, plan_scenario
    from oos.executive.scenario.loader import load_scenario

    out = out or sys.stdout
    err = err or sys.stderr
    scenario = load_scenario(path)
    kin = kinematics(scenario)
    outcome = plan_scenario(scenario, kin, limits, explain, motion_for(kin) if motion else None)
    if not outcome.ok:
        detail: list[str] = []
        if explain and outcome.failure_path:
            detail.append("failed under:")
            detail += [f"  {'  ' * depth}{task}" for depth, task in enumerate(outcome.failure_path)]
        raise CommandError(
            ExitCode.NO_PLAN, f"no plan for {scenario.name}: {outcome.failure}", detail
        )
    if json_out:
        out.write(json.dumps(plan_document(scenario.name, outcome), indent=1) + "\n")
    else:
        out.write(format_plan(scenario.name, outcome))
    if explain and outcome.tree is not None:
        tree_to = err if json_out else out
        print("decomposition:", file=tree_to)
        for line in outcome.tree.lines()[1:]:
            print(line[2:], file=tree_to)
    return ExitCode.OK
