"""Workspace model benchmark: build time, batch lookup rate, pose-grid intersection time.

Prints the time to build all 32 classes on every core (and the IK calls made), lookups per
second through the vectorised batch call, and the time to AND two pose grids of 10^6 cells.
`--json` adds a machine-readable last line.

Run: .venv/bin/python bench/workspace.py [--json]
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
from oos.kin_core import workspace

ROOT = Path(__file__).resolve().parent.parent


def best_of(n: int, f: object) -> float:
    """Smallest wall time (s) of n calls of f()."""
    assert callable(f)
    times = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()

    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    model, stats = workspace.build(arm, workspace.BuildSettings())

    rng = np.random.default_rng(1)
    n = 2_000_000
    r = model.radius
    rows = np.column_stack(
        [
            rng.integers(-20, 20, (n, 3)),
            rng.integers(0, 8, n),
            rng.integers(0, 8, n),
            rng.integers(0, 6, n),
            rng.integers(-20, 20, (n, 3)),
        ]
    ).astype(np.int32)
    rows[:, 6:9] = rows[:, 0:3] + rng.integers(-r, r + 1, (n, 3))  # mostly within the table
    lookup_s = best_of(3, lambda: model.reaches_batch(rows))

    lo, hi = (0, 0, 0), (99, 99, 99)  # 10^6 cells
    a = kin_core.PoseGrid(lo, hi)
    b = kin_core.PoseGrid(lo, hi)
    a.words()[:] = rng.integers(0, 2**63, a.cells, dtype=np.uint64)
    b.words()[:] = rng.integers(0, 2**63, b.cells, dtype=np.uint64)
    expected = a.words() & b.words()
    intersect_s = best_of(5, lambda: a.intersect(b))
    assert np.array_equal(a.words(), expected)

    t = time.perf_counter()
    for f in range(6):
        model.poses_reaching_all([((0, 0, 0), f), ((1, 0, 0), f), ((2, 0, 0), f)])
    heuristic_ms = (time.perf_counter() - t) * 1e3 / 6

    figures = {
        "cores": os.cpu_count(),
        "build_s": round(stats["seconds"], 3),
        "ik_calls": int(stats["ik_calls"]),
        "ik_problems": int(stats["ik_problems"]),
        "targets": int(stats["targets"]),
        "reachable": int(stats["reachable"]),
        "lookups_per_s": round(n / lookup_s),
        "intersect_1e6_cells_ms": round(intersect_s * 1e3, 3),
        "poses_reaching_all_3_targets_ms": round(heuristic_ms, 3),
    }
    print(f"workspace model, {arm.model.name}, {figures['cores']} cores")
    print(
        f"build of 32 classes: {stats['seconds']:.2f} s (target <= 30 s), "
        f"{figures['ik_calls']} IK calls for {figures['targets']} targets "
        f"({figures['ik_problems']} distinct after the base-yaw symmetry)"
    )
    print(f"batch lookups: {n / lookup_s / 1e6:.1f} M/s (target >= 1 M/s)")
    print(
        f"AND of two 10^6-cell pose grids: {figures['intersect_1e6_cells_ms']:.2f} ms "
        "(target <= 5 ms)"
    )
    print(f"poses reaching 3 targets (grid AND + ranking): {heuristic_ms:.3f} ms")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
