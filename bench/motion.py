"""Arm motion: how long it takes to check and to plan the joint path of a pick or a place.

Two parts, both with kin_core's JointPathChecker (every sample 1 cm apart at most, FCL) and
JointPathPlanner (straight; retreat and approach through the stow configuration; RRTConnect):

1. A fixed client (the one of tests/kin_core/test_joint_path_planner.py): the tool on one
   module's face, then on another's, a third module between them on the straight way. Timed
   `--repeats` times: the check of the straight path, and the plan round the module.
2. The paper's stacks (Tables 1 and 2, N = 10..20, k = 1..9, same and reversed order) and the
   Fig. 4 exchange, planned by the executive as today (no motion). Their pick and place steps
   are replayed in order: the arm goes from the previous step's joints to the next, the held
   module in the gripper. "today" checks the straight joint path the arm would take now
   (it keeps its joints while the servicer moves); "planned" first stows the arm at each
   position_servicer and plans every motion with JointPathPlanner, with the face normals
   (minus the gripper's z axis at a grasp) for the retreat and approach lines. The scene: each
   module near the base a box (payload keep-outs for unturned modules), the held module left
   out and held as it was at its pick. "turned" counts places whose joints hold the module
   off the grid (the place's free roll): no motion puts such a module in its cell.

The stow configuration is no field of the arm file yet: STOW is the LWR folded over its body
(the most compact of 40,000 random collision-free configurations with a module held, found
once; all joints 0, the arm straight up, hits modules above the base at many poses).

A dispatch's wait for its motion is the time to build its scene and plan its path (all its
motions: the stow at a position_servicer, the pick or place). The target is 20 ms at most.
The machine's speed is printed before and after (bench/paper_tables.py's speed_probe_ms):
figures of two runs compare only beside their probes.

Run: .venv/bin/python bench/motion.py [--json] [--repeats R] [--quick] [--stow q1,...,q7]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from paper_tables import BLOCKS, MOVES, speed_probe_ms  # noqa: E402

from oos import kin_core  # noqa: E402
from oos.data import ARMS, SCENARIOS  # noqa: E402
from oos.executive.domain.arm_kinematics import ArmKinematics  # noqa: E402
from oos.executive.domain.planner import plan_goals  # noqa: E402
from oos.executive.scenario.loader import parse_scenario  # noqa: E402
from oos.executive.scenario.writer import stack_scenario  # noqa: E402
from oos.kin_core import workspace  # noqa: E402
from oos.msgs import FACES  # noqa: E402

ARM = kin_core.load_arm(ARMS / "lwr4.yaml")
STOW = np.array([0.0, 1.258, -2.517, -1.453, -0.162, 1.919, 0.0])
Vector = NDArray[np.float64]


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


# -- part 2: the motions of real plans -------------------------------------------------------
@dataclass
class Motion:
    """One arm motion of a replayed plan, in the frame of its base cell."""

    step: int  # index of the plan step it belongs to
    kind: str  # "pick", "place" or "stow"
    base_cell: list[int]
    base: Vector
    start: Vector
    goal: Vector
    occupancy: list[tuple[list[int], int, int]]  # (cell, module id, payload bits)
    exclude: int
    grasped: kin_core.GraspedModule | None
    touched: list[int]
    start_normal: Vector | None
    goal_normal: Vector | None

    def turned_deg(self) -> float:
        """For a place: how far (deg) the held module, as the gripper holds it since the
        pick, is turned off the grid at the goal (the place joints' free roll; 0 when the
        module arrives square in its cell)."""
        if self.kind != "place" or self.grasped is None:
            return 0.0
        frame = self.base @ ARM.model.forward(self.goal) @ self.grasped.pose_in_tool
        cosine = float(np.abs(frame[:3, :3]).max(axis=0).min())
        return float(np.degrees(np.arccos(min(1.0, cosine))))


@dataclass
class Arm:
    """Where the replayed arm is: its joints, pose, held module, the face it touches."""

    q: Vector
    pose: tuple[list[int], int, int]  # base cell, offset index, orientation
    held: tuple[int, kin_core.GraspedModule] | None = None
    touching: int | None = None  # the module (in the scene) whose face the tool touches
    normal: Vector | None = None  # outward normal of the face at the gripper, client frame
    modules: dict[int, tuple[list[int], int]] = field(default_factory=dict)


def pose_of(raw: dict[str, Any]) -> tuple[list[int], int, int]:
    o = raw["offset"]
    return list(raw["cell"]), o[0] + 2 * o[1] + 4 * o[2], int(raw["orientation"])


def payload_bits(module: dict[str, Any]) -> int:
    """Payload directions of an unturned module (a turned one's are not modelled here)."""
    if any(module.get("orientation", [0, 0, 0])):
        return 0
    return sum(1 << FACES.index(f) for f in module.get("payload", {}))


def normal_at(base: Vector, q: Vector) -> Vector:
    """The outward normal of the face grasped at q: the gripper's z axis points into it."""
    frame: Vector = base @ ARM.model.forward(q)
    return -frame[:3, 2]


def replay(doc: dict[str, Any], steps: list[dict[str, Any]], edge: float) -> list[Motion]:
    """The arm motions of a plan's steps, in order; `stow`: stow at each position_servicer."""
    ids = {m["id"]: i for i, m in enumerate(doc["modules"])}
    arm = Arm(q=STOW, pose=pose_of(doc["servicer"]))
    arm.modules = {ids[m["id"]]: (list(m["cell"]), payload_bits(m)) for m in doc["modules"]}
    out: list[Motion] = []

    def motion(i: int, kind: str, goal: Vector, goal_touch: int | None) -> None:
        cell, offset, orientation = arm.pose
        base = kin_core.base_transform([0, 0, 0], offset, orientation, edge)
        touched = [m for m in (arm.touching, goal_touch) if m is not None]
        occupancy = [(c, m, p) for m, (c, p) in arm.modules.items()]
        out.append(
            Motion(
                i,
                kind,
                cell,
                base,
                arm.q,
                goal,
                occupancy,
                arm.held[0] if arm.held else -1,
                arm.held[1] if arm.held else None,
                touched,
                arm.normal,
                normal_at(base, goal) if kind != "stow" else None,
            )
        )

    for i, s in enumerate(steps):
        if s["op"] == "position_servicer":
            if not np.array_equal(arm.q, STOW):
                motion(i, "stow", STOW, None)
                arm.q, arm.touching, arm.normal = STOW, None, None
            arm.pose = pose_of(s["pose"])
        elif s["op"] in ("pick", "place"):
            q = np.array(s["joints"])
            module = ids[s["module"]]
            cell, offset, orientation = arm.pose
            base = kin_core.base_transform([0, 0, 0], offset, orientation, edge)
            if s["op"] == "pick":
                motion(i, "pick", q, module)
                where = arm.modules.pop(module)[0]
                centre = edge * (np.array(where) - cell)
                size = [edge] * 3
                held = kin_core.GraspedModule.held_at(ARM.model, base, q, centre, size, module)
                arm.held = (module, held)
                arm.touching = None  # the held module is not in the scene; it leaves along:
                arm.normal = normal_at(base, q)
            else:
                motion(i, "place", q, None)
                bits = payload_bits(doc["modules"][module]) if not any(s["orientation"]) else 0
                arm.modules[module] = (list(s["cell"]), bits)
                arm.held, arm.touching, arm.normal = None, module, normal_at(base, q)
            arm.q = q
    return out


def scene_of(m: Motion) -> kin_core.CollisionScene:
    occupancy = kin_core.CellOccupancy()
    for cell, module, bits in m.occupancy:
        occupancy.occupy(cell, module, bits)
    scene = kin_core.CollisionScene(ARM.model)
    kin_core.add_module_boxes(scene, occupancy, m.base_cell, 0.4, m.exclude)
    return scene


def measure(motions: list[Motion], today: list[Motion]) -> dict[str, Any]:
    """Per motion: the straight check today, the planned path (scene build included)."""
    checker, planner = kin_core.JointPathChecker(ARM.model), kin_core.JointPathPlanner(ARM.model)
    straight_collides, check_ms = 0, []
    for m in today:
        scene = scene_of(m)
        t0 = time.perf_counter()
        r = checker.check(scene, m.base, np.array([m.start, m.goal]), m.grasped, m.touched)
        check_ms.append(ms_since(t0))
        straight_collides += not r.ok
    strategies: dict[str, int] = {}
    failures: list[str] = []
    turned = sum(m.turned_deg() > 1.0 for m in motions)
    plan_ms: list[float] = []
    per_step: dict[int, float] = {}
    for m in motions:
        t0 = time.perf_counter()
        scene = scene_of(m)
        plan = planner.plan(
            scene,
            m.base,
            m.start,
            m.goal,
            m.grasped,
            m.touched,
            m.start_normal,
            m.goal_normal,
            STOW,
        )
        ms = ms_since(t0)
        plan_ms.append(ms)
        per_step[m.step] = per_step.get(m.step, 0.0) + ms
        strategies[plan.strategy] = strategies.get(plan.strategy, 0) + 1
        if not plan.success:
            why = f" (held module turned {m.turned_deg():.0f} deg)" if m.turned_deg() > 1 else ""
            failures.append(f"step {m.step} {m.kind}{why}: {plan.failure}")
    return {
        "pick_place_steps": len(today),
        "straight_colliding_today": straight_collides,
        "straight_check_ms": spread(check_ms),
        "motions_planned": len(motions),
        "places_turned": turned,
        "strategies": strategies,
        "failures": failures,
        "motion_ms": spread(plan_ms),
        "dispatch_wait_ms": spread(list(per_step.values())),
        "total_ms": round(sum(plan_ms), 1),
    }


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
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--quick", action="store_true", help="N = 10 stacks only")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    parser.add_argument("--stow", type=str, default=None, help="stow joints, radians: q1,...,q7")
    args = parser.parse_args()
    if args.stow:
        STOW[:] = [float(v) for v in args.stow.split(",")]
    probes = [speed_probe_ms()]
    fixed = fixed_client(args.repeats)
    model, _ = workspace.load_or_build(ARM)
    rows: dict[str, Any] = {}
    for name, doc in plans(args.quick):
        sc = parse_scenario(doc, f"<{doc['name']}>")
        outcome = plan_goals(sc.state, sc.goals, ArmKinematics(ARM, model))
        if not outcome.ok:
            rows[name] = {"task_plan": f"failed: {outcome.failure}"}
            continue
        steps = [dict(s) for s in outcome.steps]
        motions = replay(doc, steps, float(doc["edge"]))
        today = [
            Motion(
                m.step,
                m.kind,
                m.base_cell,
                m.base,
                q0,
                m.goal,
                m.occupancy,
                m.exclude,
                m.grasped,
                m.touched,
                None,
                None,
            )
            for m, q0 in straight_today(motions)
        ]
        rows[name] = measure(motions, today)
    probes.append(speed_probe_ms())
    print_report(probes, fixed, rows)
    if args.json:
        print(json.dumps({"speed_probe_ms": probes, "fixed_client": fixed, "plans": rows}))


def straight_today(motions: list[Motion]) -> list[tuple[Motion, Vector]]:
    """Each pick and place with the joints the arm has today before it: those of the previous
    pick or place (it keeps them while the servicer moves; no stow)."""
    out, q = [], STOW
    for m in motions:
        if m.kind != "stow":
            out.append((m, q))
            q = m.goal
    return out


def print_report(probes: list[float], fixed: dict[str, Any], rows: dict[str, Any]) -> None:
    print(f"speed probe: {probes[0]:.0f} ms before, {probes[1]:.0f} ms after")
    print("fixed client (tool from one face to another round a module):")
    for key, value in fixed.items():
        print(f"  {key}: {value}")
    print()
    print(
        "| plan | pick/place | straight collides today | check ms median/p95 | motions | "
        "strategies | failed | turned | motion ms median/p95/max | dispatch wait ms p95/max | "
        "total ms |"
    )
    print("| --- " * 11 + "|")
    for name, r in rows.items():
        if "task_plan" in r:
            print(f"| {name} | {r['task_plan']} |")
            continue
        c, m, w = r["straight_check_ms"], r["motion_ms"], r["dispatch_wait_ms"]
        strategies = ", ".join(f"{k} {v}" for k, v in sorted(r["strategies"].items()))
        print(
            f"| {name} | {r['pick_place_steps']} | {r['straight_colliding_today']} | "
            f"{c['median']}/{c['p95']} | {r['motions_planned']} | {strategies} | "
            f"{len(r['failures'])} | {r['places_turned']} | {m['median']}/{m['p95']}/{m['max']} | "
            f"{w['p95']}/{w['max']} | {r['total_ms']} |"
        )
    for name, r in rows.items():
        for f in r.get("failures", [])[:3]:
            print(f"  {name}: {f}")


if __name__ == "__main__":
    main()
