"""`oos demo`: the main job, end to end with what exists.

Until the executive node lands this runs the kinematics core on the sample arm: it builds a
client plate in front of the servicer, asks IK + collision for every upward face, and prints
a summary.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import kin_core
from executive.exit_codes import ExitCode

ROOT = Path(__file__).resolve().parents[3]


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("demo", help="run the main job end to end")
    p.add_argument("--arm", type=Path, default=ROOT / "data" / "arms" / "lwr4.yaml")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    arm = kin_core.load_arm(args.arm)
    model = arm.model
    edge = 0.40
    scene = kin_core.CollisionScene(model)
    cells = [(i, j) for i in range(-2, 3) for j in range(1, 4)]
    for tag, (i, j) in enumerate(cells):
        scene.add_box([edge * i, edge * j, 0.0], [edge, edge, edge], tag=tag)
    base = np.eye(4)
    base[2, 3] = 0.0
    solver = kin_core.IkSolver(model)
    start = time.perf_counter()
    reachable = 0
    collision_free = 0
    for tag, (i, j) in enumerate(cells):
        target = np.diag([1.0, -1.0, -1.0, 1.0])  # z axis down, into the module's top face
        target[:3, 3] = [edge * i, edge * j, edge / 2]
        result = solver.solve(target, 0.5 * (model.lower + model.upper))
        reachable += result.success
        if result.success and scene.is_collision_free(base, result.q, ignore_tag=tag):
            collision_free += 1
    ms = (time.perf_counter() - start) * 1e3
    print(f"arm {model.name} ({model.dof} joints, reach {model.reach:.3f} m)")
    print(f"client plate: {len(cells)} modules of {edge} m; top faces grasped from above")
    print(f"reachable by IK: {reachable}/{len(cells)}; also collision-free: {collision_free}")
    print(f"time: {ms:.1f} ms for {len(cells)} IK + collision checks")
    return ExitCode.OK
