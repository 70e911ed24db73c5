"""Arm motion: what it takes to check and to plan the joint paths of whole plans.

Two parts, both with kin_core's JointPathChecker (every sample 1 cm apart at most, FCL) and
JointPathPlanner (straight; retreat and approach through the stow configuration; RRTConnect):

1. A fixed client (the one of tests/kin_core/test_joint_path_planner.py): the tool on one
   module's face, then on another's, a third module between them on the straight way. Timed
   `--repeats` times: the check of the straight path, and the plan round the module.
2. The paper's stacks (Tables 1 and 2, N = 10..20, k = 1..9, same and reversed order) and the
   Fig. 4 exchange, each planned twice by `plan_goals`: the task plan alone ("without
   motion", the Tables 1-2 cell, median of `--repeats` runs) and with `domain.motion`'s
   MotionPlanner ("with motion", one run: every pick and place gets its path, a motion not
   found refuses its step from that pose and the task is planned again). Both plans are
   replayed on the scenario's true world with the arm stub's own check (`oos.sim.motion`,
   the one the stub runs on every command): "straight collides" counts the pick/place steps
   of the plan without motion whose straight joint motion collides (the arm moving from the
   previous pick or place's joints, riding along as it is while the servicer moves), "body"
   its servicer moves in which the body, or the arm and the module it carries, cross a
   module, "off the grid" its places whose joints would not
   leave the module square in its cell with its orientation; "refused" counts every step of the plan
   with motion that the check refuses (collision, body move, a place that does not land
   square), which must be 0. "turned" counts places whose joints the motion planner turned
   about the gripper so that the module lands square (the task plan leaves that roll free).

All motion is planned with the task plan, before the first dispatch: a dispatch waits 0 ms
for its motion; the price is paid at plan (and replan) time, the "motion ms" column.
The machine's speed is printed before and after (bench/paper_tables.py's speed_probe_ms):
figures of two runs compare only beside their probes.

Run: .venv/bin/python bench/motion.py [--json] [--repeats R] [--quick]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from paper_tables import BLOCKS, MOVES, speed_probe_ms  # noqa: E402

from oos import kin_core, msgs  # noqa: E402
from oos.data import ARMS, SCENARIOS  # noqa: E402
from oos.executive.domain.arm_kinematics import ArmKinematics  # noqa: E402
from oos.executive.domain.motion import MotionPlanner  # noqa: E402
from oos.executive.domain.planner import PlanOutcome, plan_goals  # noqa: E402
from oos.executive.domain.steps import step_message  # noqa: E402
from oos.executive.scenario.loader import parse_scenario  # noqa: E402
from oos.executive.scenario.writer import stack_scenario  # noqa: E402
from oos.kin_core import workspace  # noqa: E402
from oos.sim import oracle  # noqa: E402
from oos.sim.motion import ArmMotion  # noqa: E402

ARM = kin_core.load_arm(ARMS / "lwr4.yaml")


def ms_since(t0: float) -> float:
    return (time.perf_counter() - t0) * 1e3


def spread(values: list[float]) -> dict[str, float]:
    """Median, 95th percentile and maximum (ms), rounded."""
    if not values:
        return {"median": 0.0, "p95": 0.0, "max": 0.0}
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))]
    return {
        "median": round(statistics.median(ordered), 3),
        "p95": round(p95, 3),
        "max": round(ordered[-1], 3),
    }


# -- part 1: the fixed client ----------------------------------------------------------------
def fixed_client(repeats: int) -> dict[str, Any]:
    """The straight check and the plan round a module, `repeats` times each (ms)."""
    arm, edge = ARM.model, 0.4
    occupancy = kin_core.CellOccupancy()
    for cell, module in (([2, 0, 2], 1), ([0, 2, 2], 2), ([1, 1, 2], 3)):
        occupancy.occupy(cell, module)
    scene = kin_core.CollisionScene(arm)
    kin_core.add_module_boxes(scene, occupancy, [0, 0, 0], edge)
    seed = np.array([0, -0.3, 0, 1.9, 0, -0.1, 0])
    start = kin_core.IkSolver(arm).solve(kin_core.face_target([2, 0, 2], 1, edge), seed).q
    goal = start + np.array([np.pi / 2, 0, 0, 0, 0, 0, 0])
    checker, planner = kin_core.JointPathChecker(arm), kin_core.JointPathPlanner(arm)
    base, straight = np.eye(4), np.array([start, goal])
    check_ms, plan_ms = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        checked = checker.check(scene, base, straight, touched=[1, 2])
        check_ms.append(ms_since(t0))
        t0 = time.perf_counter()
        plan = planner.plan(scene, base, start, goal, touched=[1, 2])
        plan_ms.append(ms_since(t0))
    assert not checked.ok and plan.success and plan.strategy == "sampled", plan.failure
    return {
        "straight_check_ms": spread(check_ms),
        "straight_samples": checked.samples,
        "plan_round_ms": spread(plan_ms),
        "plan_waypoints": len(plan.path),
        "plan_samples": plan.check.samples,
        "rrt_iterations": plan.iterations,
    }


# -- part 2: whole plans --------------------------------------------------------------------
def plan_once(
    doc: dict[str, Any], model: kin_core.WorkspaceModel, motion: MotionPlanner | None
) -> tuple[float, PlanOutcome]:
    """One timed plan (fresh state and kinematics; parsing not timed): (ms, outcome)."""
    sc = parse_scenario(doc, f"<{doc['name']}>")
    kin = ArmKinematics(ARM, model)
    t0 = time.perf_counter()
    out = plan_goals(sc.state, sc.goals, kin, motion=motion)
    return ms_since(t0), out


def stub_replay(doc: dict[str, Any], steps: list[dict[str, Any]]) -> dict[str, int]:
    """The plan replayed on the scenario's true world with the arm stub's motion check:
    refusals by kind of step; the arm goes on as commanded after a refusal."""
    world = oracle.World(doc)
    arm = ArmMotion(ARM, float(doc.get("edge", 0.4)))
    counts = {"pick_place": 0, "pick_place_refused": 0, "body_refused": 0, "off_grid": 0}
    counts["refused"] = 0
    for s in steps:
        step = step_message(s)
        got = arm.follow(world, step)
        arm_step = isinstance(step, msgs.Pick | msgs.Place)
        counts["pick_place"] += arm_step
        if got is not None:
            counts["refused"] += 1
            collides = got.fault is not None
            counts["pick_place_refused"] += arm_step and collides
            counts["off_grid"] += not collides
            counts["body_refused"] += not arm_step
            arm.follow(world, step, check=False)
        verdict = oracle.apply_step(world, s)
        assert verdict.reason is None, verdict.reason
    return counts


def turned(plain: list[dict[str, Any]], moved: list[dict[str, Any]]) -> int:
    """Places the motion planner turned about the gripper (same module and cell)."""
    places = {(s["module"], tuple(s["cell"])): s["joints"] for s in plain if s["op"] == "place"}
    return sum(
        s["op"] == "place"
        and places.get((s["module"], tuple(s["cell"]))) not in (None, s["joints"])
        for s in moved
    )


def measure(
    name: str, doc: dict[str, Any], model: kin_core.WorkspaceModel, repeats: int
) -> dict[str, Any]:
    """One row: the plan without motion (median of `repeats`) and with it (one run)."""
    plain_ms = []
    for _ in range(repeats):
        ms, plain = plan_once(doc, model, None)
        plain_ms.append(ms)
    if not plain.ok:
        return {"task_plan": f"failed: {plain.failure}"}
    ms, moved = plan_once(doc, model, MotionPlanner(ARM, float(doc.get("edge", 0.4))))
    row: dict[str, Any] = {
        "task_ms": round(statistics.median(plain_ms), 3),
        "with_motion_ms": round(ms, 1),
        "motion_ms": round(moved.motion_ms, 1),
        "blocks": len(moved.motion_blocks),
        "steps": [len(plain.steps or []), len(moved.steps or [])],
    }
    row["today"] = stub_replay(doc, plain.steps or [])
    if moved.steps is None:
        row["failure"] = moved.failure
        return row
    row["after"] = stub_replay(doc, moved.steps)
    row["turned"] = turned(plain.steps or [], moved.steps)
    return row


def plans(quick: bool) -> list[tuple[str, dict[str, Any]]]:
    """The paper's stack scenarios (N = 10 only if quick) and the Fig. 4 exchange."""
    blocks = BLOCKS[:1] if quick else BLOCKS
    docs = [
        (f"N={n} k={k}{' rev' if r else ''}", stack_scenario(n, k, r))
        for r in (False, True)
        for n in blocks
        for k in MOVES
    ]
    docs.append(
        ("Fig. 4 exchange", yaml.safe_load((SCENARIOS / "exchange-plate-3x3.yaml").read_text()))
    )
    return docs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="N = 10 stacks only")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    args = parser.parse_args()
    probes = [speed_probe_ms()]
    fixed = fixed_client(args.repeats)
    model, _ = workspace.load_or_build(ARM)
    rows = {name: measure(name, doc, model, args.repeats) for name, doc in plans(args.quick)}
    probes.append(speed_probe_ms())
    print_report(probes, fixed, rows)
    if args.json:
        print(json.dumps({"speed_probe_ms": probes, "fixed_client": fixed, "plans": rows}))


def print_report(probes: list[float], fixed: dict[str, Any], rows: dict[str, Any]) -> None:
    print(f"speed probe: {probes[0]:.0f} ms before, {probes[1]:.0f} ms after")
    print("fixed client (tool from one face to another round a module):")
    for key, value in fixed.items():
        print(f"  {key}: {value}")
    print()
    print(
        "| plan | steps without / with motion | plan ms without motion (median) | "
        "plan ms with motion | of which motion ms | refused motions | pick/place | "
        "straight collides | body crosses | places off the grid | refused by the stub with "
        "motion | turned |"
    )
    print("| --- " * 12 + "|")
    totals = {"pick_place": 0, "straight": 0, "after": 0}
    for name, r in rows.items():
        if "task_plan" in r:
            print(f"| {name} | {r['task_plan']} |")
            continue
        t = r["today"]
        after = r.get("after", {}).get("refused", "no plan")
        totals["pick_place"] += t["pick_place"]
        totals["straight"] += t["pick_place_refused"]
        totals["after"] += after if isinstance(after, int) else 0
        print(
            f"| {name} | {r['steps'][0]} / {r['steps'][1]} | {r['task_ms']} | "
            f"{r['with_motion_ms']} | {r['motion_ms']} | {r['blocks']} | {t['pick_place']} | "
            f"{t['pick_place_refused']} | {t['body_refused']} | {t['off_grid']} | {after} | "
            f"{r.get('turned', '')} |"
        )
    share = 100.0 * totals["straight"] / max(1, totals["pick_place"])
    print(
        f"\nwithout motion: {totals['straight']} of {totals['pick_place']} pick/place steps "
        f"({share:.1f} %) collide on their straight joint motion; with motion the stub "
        f"refuses {totals['after']} steps. A dispatch waits 0 ms for its motion (planned "
        "with the task plan)."
    )
    for name, r in rows.items():
        if "failure" in r:
            print(f"  {name}: {r['failure']}")


if __name__ == "__main__":
    main()
