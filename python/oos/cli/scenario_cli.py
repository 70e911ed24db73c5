"""What `oos plan` and `oos stack` do, as functions the lead's `cli.py` calls.

Exit codes (`executive.exit_codes.ExitCode`, the one table of `oos`): 0 a plan was found
(or a file written), 2 bad input (the scenario is invalid, or bad arguments), 3 no plan
exists (the reason goes to stderr); the numbers are docs/domain.md#files's.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from oos.cli.exit_codes import ExitCode
from oos.executive.domain.kinematics import Kinematics
from oos.executive.domain.planner import PlanOutcome, plan_document, plan_scenario
from oos.executive.htn.engine import Limits
from oos.executive.scenario.loader import Scenario, ScenarioError, load_scenario
from oos.executive.scenario.writer import stack_scenario, write_scenario

KinematicsFactory = Callable[[Scenario], Kinematics]
"""Builds the kinematics for a loaded scenario (its `arm` file and grid `edge`)."""


def format_step(i: int, s: dict[str, Any]) -> str:
    """One numbered, readable plan line."""
    op = s["op"]
    if op == "position_servicer":
        p = s["pose"]
        what = f"cell {p['cell']} offset {p['offset']} orientation {p['orientation']}"
    elif op == "pick":
        what = f"{s['arm']} {s['module']} by face {s['face']}"
    elif op == "place":
        what = f"{s['arm']} {s['module']} at {s['cell']} orientation {s['orientation']}"
    else:
        what = f"{s['a'][0]} {s['a'][1]} / {s['b'][0]} {s['b'][1]}"
    return f"{i:4d}. {op:<18} {what}"


def format_plan(name: str, outcome: PlanOutcome) -> str:
    """The numbered plan listing with a one-line header."""
    steps = outcome.steps or []
    head = (
        f"plan for {name}: {len(steps)} steps, {outcome.time_ms:.2f} ms, "
        f"{outcome.expansions} expansions"
    )
    return "\n".join([head, *(format_step(i + 1, s) for i, s in enumerate(steps))]) + "\n"


def plan_command(
    path: str | Path,
    json_out: bool,
    explain: bool,
    kinematics: KinematicsFactory,
    limits: Limits | None = None,
    out: TextIO | None = None,
    err: TextIO | None = None,
) -> int:
    """`oos plan SCENARIO [--json] [--explain]`: load, plan, print; returns the exit code.

    `--json` prints exactly the section 8 document on stdout. `--explain` adds the
    decomposition tree (stdout, or stderr with `--json`), and on failure the chain of tasks
    down to the one that failed.
    """
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        scenario = load_scenario(path)
    except ScenarioError as e:
        print(f"oos plan: {e}", file=err)
        return ExitCode.BAD_INPUT
    outcome = plan_scenario(scenario, kinematics(scenario), limits, explain)
    tree_to = err if json_out else out
    if not outcome.ok:
        print(f"oos plan: no plan for {scenario.name}: {outcome.failure}", file=err)
        if explain and outcome.failure_path:
            print("failed under:", file=err)
            for depth, task in enumerate(outcome.failure_path):
                print(f"  {'  ' * depth}{task}", file=err)
        return ExitCode.NO_PLAN
    if json_out:
        out.write(json.dumps(plan_document(scenario.name, outcome), indent=1) + "\n")
    else:
        out.write(format_plan(scenario.name, outcome))
    if explain and outcome.tree is not None:
        print("decomposition:", file=tree_to)
        for line in outcome.tree.lines()[1:]:
            print(line[2:], file=tree_to)
    return ExitCode.OK


def stack_command(
    blocks: int, move: int, reverse: bool, out: str | Path, err: TextIO | None = None
) -> int:
    """`oos stack N K [--reverse] OUT`: write the paper's stack scenario (Fig. 6).

    `out` is a file, or a directory in which `<name>.yaml` is written. Prints the path.
    """
    err = err or sys.stderr
    try:
        doc = stack_scenario(blocks, move, reverse)
    except ValueError as e:
        print(f"oos stack: {e}", file=err)
        return ExitCode.BAD_INPUT
    target = Path(out)
    if target.is_dir() or str(out).endswith("/"):
        target = target / f"{doc['name']}.yaml"
    written = write_scenario(doc, target)
    print(written, file=sys.stdout)
    return ExitCode.OK
