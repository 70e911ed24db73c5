"""The paper's Tables 1 and 2 (section 7) with the real kinematics, beside the paper's figures.

A stack of N modules; the k at the far end move to the other end, in the same order
(Table 1) or the reversed order (Table 2, which forces temporary places). Each cell is the
median planning time in ms over `--repeats` runs of `plan_goals` with a fresh
`ArmKinematics` (the KUKA LWR 4+ workspace model, KDL IK and FCL collision of kin_core), so
no IK or collision answer carries over from one run to the next. The workspace model is
loaded (or built) once, and so are the tables derived from it alone, which every
ArmKinematics over it shares (its reachable set, its answers to pose queries): that is how
the executive plans and replans. The time is wall time around `plan_goals`, kinematics
included; parsing the scenario and building the adapter are not timed. As in `oos exec`,
what is loaded before the timed runs is frozen for the cyclic collector (`gc.freeze`). One
more figure shows the first plan over a freshly loaded model, before any of its tables
exist.

Beyond the paper: N = 100 and 1000 with k = 9 (ratio to N = 10, which should stay <= 1.5)
and k = 25, 50 at N = 100 (growth with the number of modules moved). Every plan is checked
by the oracle of the simulated arm, oos.sim.oracle (the rules written apart from the
executive; workspace-model reach, IK + collision and the servicer body included); the
repeats of one cell must give the same plan (determinism).

The machine's speed is printed too, before and after the timed runs: the best of three
runs of a fixed pure-Python loop (`speed_probe_ms`). On a shared host it drifts (up to a
third within minutes has been seen here), and the planning times drift with it, so two
runs of this bench compare only beside their probes.

Run: .venv/bin/python bench/paper_tables.py [--json] [--repeats R] [--db PATH]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from oos import kin_core
from oos.data import ARMS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.kinematics import Kinematics
from oos.executive.domain.planner import PlanOutcome, plan_goals
from oos.executive.scenario.loader import parse_scenario
from oos.executive.scenario.writer import stack_scenario
from oos.kin_core import workspace
from oos.sim import oracle

BLOCKS = (10, 12, 14, 16, 20)
MOVES = (1, 3, 6, 9)
PAPER: dict[bool, dict[int, list[float]]] = {
    False: {
        10: [2.34, 6.73, 14.01, 21.96],
        12: [2.19, 6.79, 14.01, 21.96],
        14: [2.21, 6.75, 14.08, 21.87],
        16: [2.23, 6.79, 14.16, 22.05],
        20: [2.29, 7.01, 14.57, 22.61],
    },
    True: {
        10: [2.14, 14.78, 75.67, 21425.14],
        12: [2.01, 14.48, 89.27, 1411.93],
        14: [2.04, 14.31, 84.41, 1398.97],
        16: [2.09, 13.58, 77.76, 1409.27],
        20: [2.14, 14.82, 83.93, 1428.91],
    },
}
LARGE = (100, 1000)
MANY_MOVES = (25, 50)

Validator = Callable[[dict[str, Any], list[dict[str, Any]]], list[str]]


def _validator(kin: ArmKinematics) -> tuple[str, Validator]:
    """The oracle (oos.sim.oracle), with kinematics of its own: workspace-model reach, then
    IK + collision in its own scene, and the servicer body's cells from the arm file's box."""
    body = kin.arm_file.model.description.servicer_body
    cells = oracle.servicer_body_cells(tuple(body.center), tuple(body.size), kin.edge)
    checks = oracle.ArmChecks(kin.arm_file, kin.model, body=cells)

    def check(doc: dict[str, Any], steps: list[dict[str, Any]]) -> list[str]:
        return oracle.validate_plan(doc, steps, kinematics=checks)

    return "the oracle (oos.sim.oracle)", check


Cell = tuple[int, int, bool]


KinFactory = Callable[[], Kinematics]
"""A fresh kinematics object per run, so no IK or collision answer carries over (the
workspace model's own tables are shared, as in the executive)."""


def time_plan(doc: dict[str, Any], kin: KinFactory) -> tuple[float, PlanOutcome]:
    """One timed plan of a scenario document (fresh state, fresh kinematics; parsing not
    timed); (ms, outcome)."""
    sc = parse_scenario(doc, f"<{doc['name']}>")
    k = kin()
    t0 = time.perf_counter()
    out = plan_goals(sc.state, sc.goals, k)
    return (time.perf_counter() - t0) * 1e3, out


def timed_rounds(
    cells: Sequence[Cell], kin: KinFactory, repeats: int
) -> tuple[dict[Cell, list[float]], dict[Cell, PlanOutcome]]:
    """`repeats` rounds over all stack `cells` (round-robin, so a burst of load elsewhere on
    the machine touches one run of many cells rather than every run of one): the times of
    each cell and its first outcome. The repeats of a cell must give the same plan."""
    times: dict[Cell, list[float]] = {c: [] for c in cells}
    first: dict[Cell, PlanOutcome] = {}
    for _ in range(repeats):
        for c in cells:
            ms, out = time_plan(stack_scenario(*c), kin)
            times[c].append(ms)
            if c not in first:
                first[c] = out
            elif out.steps != first[c].steps:
                raise SystemExit(f"{c}: the repeats gave different plans")
    return times, first


def run_cells(
    arm: kin_core.ArmFile,
    model: kin_core.WorkspaceModel,
    cells: list[Cell],
    repeats: int,
    validate: Validator,
) -> dict[Cell, dict[str, Any]]:
    """Per cell of `timed_rounds` (fresh ArmKinematics per run) the median and the plan's
    shape, the plan checked by `validate`."""
    times, first = timed_rounds(cells, lambda: ArmKinematics(arm, model), repeats)
    rows: dict[Cell, dict[str, Any]] = {}
    for c in cells:
        blocks, move, reverse = c
        doc = stack_scenario(blocks, move, reverse)
        out = first[c]
        row: dict[str, Any] = {
            "scenario": doc["name"],
            "blocks": blocks,
            "move": move,
            "reversed": reverse,
            "median_ms": statistics.median(times[c]),
            "min_ms": min(times[c]),
            "expansions": out.expansions,
        }
        if out.steps is None:
            row.update(steps=0, picks=0, failure=out.failure)
        else:
            errors = validate(doc, out.steps)
            if errors:
                raise SystemExit(f"{doc['name']}: invalid plan: {errors[:3]}")
            row.update(steps=len(out.steps), picks=sum(1 for s in out.steps if s["op"] == "pick"))
        rows[c] = row
    return rows


def speed_probe_ms() -> float:
    """Best of three runs of a fixed pure-Python loop, ms: how fast this machine runs
    interpreted code right now (planning is mostly that)."""
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        total = 0
        for i in range(1_000_000):
            total += i & 7
        best = min(best, (time.perf_counter() - t0) * 1e3)
    return best


def first_plan_ms(arm: kin_core.ArmFile, db: Path) -> tuple[float, float]:
    """(ms to make the first ArmKinematics over a freshly loaded model, which reads its
    reachable set; ms of the first plan over it, N = 10, k = 9 reversed): what the shared
    tables save the later plans."""
    model, _ = workspace.load_or_build(arm, db)
    t0 = time.perf_counter()
    kin = ArmKinematics(arm, model)
    made_ms = (time.perf_counter() - t0) * 1e3
    ms, _ = time_plan(stack_scenario(10, 9, True), lambda: kin)
    return made_ms, ms


def _table(title: str, rows: dict[tuple[int, int], dict[str, Any]], paper: Any) -> list[str]:
    head = " | ".join(f"k={k}" for k in MOVES)
    out = [title, "", f"| N | {head} |", "| --- |" + " --- |" * len(MOVES)]
    for n in BLOCKS:
        cells = []
        for j, k in enumerate(MOVES):
            r = rows[(n, k)]
            cells.append(f"{r['median_ms']:.2f} ({paper[n][j]:.2f})")
        out.append(f"| {n} | " + " | ".join(cells) + " |")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="runs per cell (median)")
    parser.add_argument("--db", type=Path, default=None, help="workspace model cache")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    args = parser.parse_args()

    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    t0 = time.perf_counter()
    model, info = workspace.load_or_build(arm, args.db or workspace.default_db_path())
    load_s = time.perf_counter() - t0
    how, validate = _validator(ArmKinematics(arm, model))
    # Warm up (imports, first C++ calls) on a scenario that is not measured first.
    time_plan(stack_scenario(10, 3, True), lambda: ArmKinematics(arm, model))
    made_ms, first_ms = first_plan_ms(arm, args.db or workspace.default_db_path())
    # As `oos exec` does once it has loaded: what is loaded is kept out of the collector's
    # passes over the oldest generation (they would otherwise scan it after some plans).
    gc.freeze()

    probe_before = speed_probe_ms()
    paper_cells = [(n, k, rev) for rev in (False, True) for n in BLOCKS for k in MOVES]
    extra_cells = [(n, 9, rev) for rev in (False, True) for n in LARGE]
    extra_cells += [(100, k, rev) for rev in (False, True) for k in MANY_MOVES]
    rows = run_cells(arm, model, paper_cells + extra_cells, args.repeats, validate)
    probe_after = speed_probe_ms()
    table: dict[bool, dict[tuple[int, int], dict[str, Any]]] = {False: {}, True: {}}
    for n, k, rev in paper_cells:
        table[rev][(n, k)] = rows[(n, k, rev)]
    large = [rows[c] for c in extra_cells]
    for r in large:
        if r["blocks"] in LARGE and r["move"] == 9:
            r["ratio_to_10"] = r["median_ms"] / table[r["reversed"]][(10, 9)]["median_ms"]
    results = [rows[c] for c in paper_cells] + large

    print(
        f"oos planner, real kinematics (LWR 4+ workspace model + KDL IK + FCL), "
        f"median of {args.repeats} runs, ms; paper's figure in brackets"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; workspace model {info.reason} in {load_s:.1f} s; "
        f"plans checked by {how}"
    )
    print(
        f"machine speed (a fixed pure-Python loop, best of 3): {probe_before:.1f} ms before "
        f"the timed runs, {probe_after:.1f} ms after"
    )
    print()
    for line in _table("Table 1: same order", table[False], PAPER[False]):
        print(line)
    print()
    for line in _table("Table 2: reversed order (temporary places)", table[True], PAPER[True]):
        print(line)
    print()
    print("Larger clients and more modules moved")
    print()
    print("| scenario | median ms | ratio to N=10 | picks | expansions |")
    print("| --- | --- | --- | --- | --- |")
    for r in large:
        ratio = f"{r['ratio_to_10']:.2f}" if "ratio_to_10" in r else "-"
        picks = f"no plan: {r['failure']}" if "failure" in r else r["picks"]
        print(f"| {r['scenario']} | {r['median_ms']:.2f} | {ratio} | {picks} | {r['expansions']} |")
    worst = max(r["median_ms"] for r in results if r["blocks"] in BLOCKS and r["move"] in MOVES)
    print()
    print(f"slowest cell of Tables 1-2: {worst:.2f} ms")
    print(
        f"first plan over a freshly loaded model (N=10, k=9 reversed): {first_ms:.2f} ms, "
        f"after {made_ms:.1f} ms to read its reachable set"
    )
    if args.json:
        print(json.dumps({"repeats": args.repeats, "cpu_count": os.cpu_count(),
                          "speed_probe_ms": [probe_before, probe_after],
                          "first_plan_ms": first_ms, "results": results}))  # fmt: skip


if __name__ == "__main__":
    main()
