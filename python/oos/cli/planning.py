"""`oos plan` and `oos scenario stack`: the planner from the command line."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("plan", help="plan a scenario (exit 0 plan, 2 bad input, 3 no plan)")
    p.add_argument("scenario", type=Path)
    p.add_argument("--json", action="store_true", help="the plan document (docs/domain.md#files)")
    p.add_argument("--explain", action="store_true", help="show the decomposition tree")
    p.add_argument("--db", type=Path, default=None, help="workspace cache file")
    p.set_defaults(run=run_plan)

    s = subparsers.add_parser("scenario", help="write evaluation scenarios")
    sub = s.add_subparsers(dest="action", required=True, metavar="ACTION")
    st = sub.add_parser(
        "stack", help="the paper's Fig. 6 stack: move K of N modules to the other end"
    )
    st.add_argument("--blocks", type=int, required=True)
    st.add_argument("--move", type=int, required=True)
    st.add_argument("--reverse", action="store_true", help="place them in inverted order")
    st.add_argument("--out", type=Path, default=Path("."), help="file or directory")
    st.set_defaults(run=run_stack)


def run_plan(args: argparse.Namespace) -> int:
    from oos.cli.scenario_cli import plan_command
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.domain.kinematics import Kinematics
    from oos.executive.scenario.loader import Scenario

    def kinematics(scenario: Scenario) -> Kinematics:
        return kinematics_for(scenario, args.db)

    return plan_command(args.scenario, args.json, args.explain, kinematics)


def run_stack(args: argparse.Namespace) -> int:
    from oos.cli.scenario_cli import stack_command

    return stack_command(args.blocks, args.move, args.reverse, args.out)
