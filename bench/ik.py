"""IK and collision benchmark on the KUKA LWR 4+ (the TRAC-IK benchmark's method).

Targets are forward kinematics of uniformly random in-limit configurations; every solve
starts from the mid-range seed. Prints success rate and time per solve on one core (batch
call with one thread, so no Python overhead per solve), the two-core batch throughput, and
the collision query time in a client-like scene. `--json` adds a machine-readable last line.

Run: .venv/bin/python bench/ik.py [--targets 10000] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from oos import kin_core
from oos.data import ARMS

ROOT = Path(__file__).resolve().parent.parent
# Reference figures from the TRAC-IK README for the LWR 4+ (10,000 targets, mid-range seed).
REFERENCE = {"KDL": (68.22, 1.82), "TRAC-IK": (99.98, 0.23)}


def client_scene(arm: kin_core.ArmModel) -> kin_core.CollisionScene:
    """A 5 x 5 plate of 0.4 m modules in front of the arm, as a servicing scene would have."""
    scene = kin_core.CollisionScene(arm)
    for i in range(-2, 3):
        for j in range(-2, 3):
            scene.add_box([0.4 * i, 1.2 + 0.4 * j, 0.2], [0.4, 0.4, 0.4], tag=5 * i + j + 12)
    return scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    args = parser.parse_args()

    arm = kin_core.load_arm(ARMS / "lwr4.yaml").model
    rng = np.random.default_rng(2026)
    q_true = rng.uniform(arm.lower, arm.upper, size=(args.targets, arm.dof))
    targets = np.stack([arm.forward(q) for q in q_true])
    seed = 0.5 * (arm.lower + arm.upper)
    solver = kin_core.IkSolver(arm)

    t0 = time.perf_counter()
    q, ok = solver.solve_batch(targets, seed, threads=1)
    one_core_ms = (time.perf_counter() - t0) * 1e3 / args.targets
    per_solve = []
    for t in targets[:2000]:
        s = time.perf_counter()
        solver.solve(t, seed)
        per_solve.append((time.perf_counter() - s) * 1e3)
    t0 = time.perf_counter()
    solver.solve_batch(targets, seed, threads=0)
    two_core_ms = (time.perf_counter() - t0) * 1e3 / args.targets

    scene = client_scene(arm)
    qs = rng.uniform(arm.lower, arm.upper, size=(20_000, arm.dof))
    t0 = time.perf_counter()
    free = scene.are_collision_free(np.eye(4), qs, threads=1)
    collision_us = (time.perf_counter() - t0) * 1e6 / len(qs)

    figures = {
        "cores": os.cpu_count(),
        "targets": args.targets,
        "success_percent": round(100.0 * float(ok.mean()), 3),
        "mean_ms_one_core": round(one_core_ms, 4),
        "median_ms_single_call": round(float(np.median(per_solve)), 4),
        "mean_ms_single_call": round(float(np.mean(per_solve)), 4),
        "mean_ms_batch_all_cores": round(two_core_ms, 4),
        "collision_query_us": round(collision_us, 2),
        "collision_free_share": round(float(free.mean()), 3),
        "within_limits": bool(all(arm.within_limits(x) for x in q[ok])),
    }
    print(f"LWR 4+, {args.targets} targets, mid-range seed, {figures['cores']} cores")
    print(f"{'solver':<22}{'success %':>10}{'mean ms':>10}")
    for name, (success, ms) in REFERENCE.items():
        print(f"{name + ' (TRAC-IK README)':<22}{success:>10.2f}{ms:>10.2f}")
    print(f"{'oos IkSolver (1 core)':<22}{figures['success_percent']:>10.2f}{one_core_ms:>10.3f}")
    print(f"median single call (Python): {figures['median_ms_single_call']:.3f} ms")
    print(f"batch on all cores: {two_core_ms:.3f} ms per solve")
    print(f"collision query (25 modules): {collision_us:.1f} us")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
