"""Whole plans: replay the steps from a scenario's start and judge them by the rules.

`validate_plan` is what the tests and the benchmarks check every plan with (docs/domain.md,
"Valid plans"): each step's preconditions, the invariants after each step, and at the end
the goal placements and an empty arm.

    errors = validate_plan(scenario_doc, steps, reaches=kin_reaches, body_cells=cells_of)

`scenario_doc` is the parsed scenario YAML, `steps` the plan's JSON steps. The kinematic
checks are optional: two plain functions (`reaches(pose_json, cell, world_dir)`,
`body_cells(pose_json)`) or a `Kinematics` (the real arm: `ArmChecks`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from oos.sim.oracle.checks import BodyFn, Callables, Kinematics, ReachFn
from oos.sim.oracle.geometry import TOOL, cell_of, rotation
from oos.sim.oracle.invariants import invariant_errors
from oos.sim.oracle.operators import apply_step
from oos.sim.oracle.world import World


def validate_plan(
    doc: dict[str, Any],
    steps: list[dict[str, Any]],
    reaches: ReachFn | None = None,
    body_cells: BodyFn | None = None,
    kinematics: Kinematics | None = None,
) -> list[str]:
    """All problems with `steps` from `doc`'s start to its goals; empty means valid. The
    replay stops at the first step that fails (a later step would be judged in a world
    that is not the plan's)."""
    kin = kinematics or Callables(reaches, body_cells)
    w = World(doc)
    for i, step in enumerate(steps):
        problems = []
        if step.get("op") in ("pick", "place") and len(step.get("joints", ())) == 0:
            problems.append("no joints")
        else:
            verdict = apply_step(w, step, kin)
            if verdict.reason is not None:
                problems.append(verdict.reason)
            else:
                problems += invariant_errors(w, kin.body_cells(w.pose))
        if problems:
            return [f"step {i} {step.get('op')}: {p}" for p in problems]
    return goal_errors(w, doc.get("goal") or [])


def goal_errors(w: World, goals: list[dict[str, Any]]) -> list[str]:
    """The goal placements `w` does not hold (orientation compared as a rotation), and a
    held module."""
    errors = []
    for g in goals:
        m = str(g["module"])
        want = rotation(g.get("orientation", [0, 0, 0]))
        if m not in w.at:
            errors.append(f"goal not met: no module {m!r}")
        elif w.at[m] != cell_of(g["cell"]) or not np.array_equal(w.rot[m], want):
            errors.append(f"goal not met: {m} is at {list(w.at[m])}, wanted {list(g['cell'])}")
    if w.grasp is not None:
        errors.append(f"the arm still holds {w.grasp[0]}")
    return errors


def wasted_work(doc: dict[str, Any], steps: list[dict[str, Any]]) -> list[str]:
    """Signs of wasted work: a pick right after releasing the same module, lock/unlock of
    one pair back to back, position_servicer twice in a row."""
    out = []
    for i in range(1, len(steps)):
        p, s = steps[i - 1], steps[i]
        if p["op"] == "position_servicer" and s["op"] == "position_servicer":
            out.append(f"steps {i - 1}-{i}: servicer moved twice")
        released = p["op"] == "unlock" and tuple(p["a"]) == TOOL
        if released and s["op"] == "pick" and p["b"][0] == s["module"]:
            out.append(f"steps {i - 1}-{i}: {s['module']} released and picked again")
        same_pair = {p["op"], s["op"]} == {"lock", "unlock"} and (
            {tuple(p["a"]), tuple(p["b"])} == {tuple(s["a"]), tuple(s["b"])}
        )
        if same_pair:
            out.append(f"steps {i - 1}-{i}: lock and unlock cancel")
    return out
