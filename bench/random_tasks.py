"""The planner on random clients with the real kinematics: solved share, picks, time tail.

Each task is a random connected client from the property tests' generator
(tests/executive/random_clients.py): a polycube of `size` modules grown from the anchor
within five layers, about 8 % of its modules with one payload face, every touching
interface pair locked, 1 + size // 200 spare modules docked on it, the servicer above it.
Its goals are where k random legal whole-module moves from the start take the modules
(legal by the rules of the simulator's oracle, oos.sim.oracle, not by the planner's code),
listed in random order: a symbolic plan exists. A task is named
`n<size>-k<k>-s<seed>` and is a function of its name alone (`--only NAME` reruns it). Task i
of a run with `--seed S` has seed S * 10000 + i; sizes and k go round (size fastest), so
every size gets the same share of tasks and of each k.

Each task is planned in this process by `plan_goals` with a fresh `ArmKinematics` over the
LWR 4+ workspace model (loaded once, its derived tables shared, as in bench/paper_tables.py
and the executive), with the planner's own limits unless `--limit S` is given; the time is
wall time around `plan_goals` (parsing not timed). Every plan is checked by the independent
validator, workspace-model reach and servicer body included.

The yardstick is the Table 1 cell N = 10, k = 9 (forward) of bench/paper_tables.py, timed
by its `time_plan` in the same run: three times before the tasks, after every tenth task
and three times after them, its median the yardstick. The targets are p95 <= 3x and max <=
10x the yardstick. p95 is the nearest-rank 95th percentile. The machine-speed probe
(`speed_probe_ms`) is printed before and after, as in bench/paper_tables.py.

`--profile NAME` runs one task under bench/plan_profile.py instead: search passes,
methods, backtracks, kinematics refusals per call site, and whether the generating walk is
a plan with the real kinematics.

Run: .venv/bin/python bench/random_tasks.py [--tasks N] [--seed S] [--sizes 30,100,300,1000]
     [--moves 3,4,5,6,7,8,9] [--limit S] [--only NAME] [--profile NAME] [--write DIR]
     [--json] [--png PATH]
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import re
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "executive"))  # the shared generator, the validator

from arm_witness import ArmWalk, feasibility  # noqa: E402
from exec_helpers import arm_validator_kinematics  # noqa: E402
from paper_tables import speed_probe_ms, time_plan  # noqa: E402
from random_clients import ClientSpec, RandomTask, SeededChooser, random_task  # noqa: E402

from oos import kin_core  # noqa: E402
from oos.data import ARMS  # noqa: E402
from oos.executive.domain.arm_kinematics import ArmKinematics  # noqa: E402
from oos.executive.domain.planner import plan_goals  # noqa: E402
from oos.executive.htn import Limits  # noqa: E402
from oos.executive.scenario.loader import parse_scenario  # noqa: E402
from oos.executive.scenario.writer import stack_scenario, write_scenario  # noqa: E402
from oos.kin_core import workspace  # noqa: E402
from oos.sim.oracle import validate_plan  # noqa: E402

SIZES = (30, 100, 300, 1000)
MOVES = (3, 4, 5, 6, 7, 8, 9)
LAYERS = 5
PAYLOAD_ONE_IN = 12
YARDSTICK = (10, 9, False)
TARGET_P95, TARGET_MAX = 3.0, 10.0
NAME = re.compile(r"n(\d+)-k(\d+)-s(\d+)(-arm)?$")
KinFactory = Callable[[], ArmKinematics]


def task_name(size: int, k: int, seed: int, arm_walk: bool = False) -> str:
    return f"n{size}-k{k}-s{seed}" + ("-arm" if arm_walk else "")


def make_task(name: str, kin: KinFactory) -> RandomTask:
    """The task of this name (`n<size>-k<k>-s<seed>`, `-arm` for a walk of moves the real
    arm can make, checked with `kin`), the same every time."""
    got = NAME.match(name)
    if got is None:
        raise SystemExit(f"{name!r}: a task name is n<size>-k<k>-s<seed>[-arm], e.g. n300-k6-s17")
    size, k = int(got[1]), int(got[2])
    spec = ClientSpec(size, LAYERS, spares=1 + size // 200, payload_one_in=PAYLOAD_ONE_IN)
    admit = (lambda doc: ArmWalk(kin(), doc)) if got[4] else None
    task = random_task(SeededChooser(name), spec, k, name, admit)
    task.doc.update(edge=0.40, arm="lwr4")
    return task


def task_names(tasks: int, seed: int, sizes: list[int], moves: list[int], arm: bool) -> list[str]:
    """The run's tasks: sizes fastest, then k, round and round."""
    out = []
    for i in range(tasks):
        size = sizes[i % len(sizes)]
        k = moves[(i // len(sizes)) % len(moves)]
        out.append(task_name(size, k, seed * 10_000 + i, arm))
    return out


@dataclass
class Row:
    """One task's result."""

    name: str
    size: int
    k: int
    walked: int
    goals: int
    ms: float
    expansions: int
    solved: bool
    picks: int = 0
    steps: int = 0
    errors: int = 0
    failure: str | None = None
    witness: str | None = None
    """For a task without a valid plan: "yes: ..." if its walk is a plan with the real
    arm (arm_witness.feasibility), else why not."""


class Bench:
    """The loaded arm and model, a fresh ArmKinematics per plan, the validator."""

    def __init__(self, db: Path | None) -> None:
        self.arm = kin_core.load_arm(ARMS / "lwr4.yaml")
        t0 = time.perf_counter()
        self.model, self.info = workspace.load_or_build(self.arm, db or workspace.default_db_path())
        self.load_s = time.perf_counter() - t0
        self.yard_ms: list[float] = []

    def kin(self) -> ArmKinematics:
        return ArmKinematics(self.arm, self.model)

    def yardstick(self, runs: int = 1) -> None:
        """Time the Table 1 cell (paper_tables.time_plan) `runs` times."""
        for _ in range(runs):
            ms, out = time_plan(stack_scenario(*YARDSTICK), self.kin)
            if not out.ok:
                raise SystemExit(f"yardstick {YARDSTICK}: no plan: {out.failure}")
            self.yard_ms.append(ms)

    def run(self, name: str, limits: Limits | None) -> Row:
        """Plan one task (timed), validate its plan."""
        task = make_task(name, self.kin)
        doc = task.doc
        size, k = (int(x) for x in NAME.match(name).groups()[:2])  # type: ignore[union-attr]
        sc = parse_scenario(doc, f"<{name}>")
        kin = self.kin()
        t0 = time.perf_counter()
        out = plan_goals(sc.state, sc.goals, kin, limits)
        ms = (time.perf_counter() - t0) * 1e3
        row = Row(name, size, k, len(task.walk), len(doc["goal"]), ms, out.expansions, out.ok)
        if out.steps is None:
            row.failure = out.failure
        else:
            errors = validate_plan(doc, out.steps, **arm_validator_kinematics(kin, self.arm))
            row.picks = sum(1 for s in out.steps if s["op"] == "pick")
            row.steps = len(out.steps)
            row.errors = len(errors)
            if errors:
                row.failure = "INVALID PLAN: " + "; ".join(errors[:3])
        if out.steps is None or row.errors:
            row.witness = feasibility(task, self.kin, self.arm)
        return row


def p95(xs: list[float]) -> float:
    """Nearest-rank 95th percentile."""
    s = sorted(xs)
    return s[max(0, math.ceil(0.95 * len(s)) - 1)]


def summary(rows: list[Row], yard: float) -> dict[str, Any]:
    """The figures of a run."""
    solved = [r for r in rows if r.solved and r.errors == 0]
    walked = sum(r.walked for r in solved)
    per_size: dict[str, Any] = {}
    for size in sorted({r.size for r in rows}):
        ms = [r.ms for r in rows if r.size == size]
        per_size[str(size)] = {
            "tasks": len(ms),
            "solved": sum(1 for r in solved if r.size == size),
            "median_ms": statistics.median(ms),
            "p95_ms": p95(ms),
            "max_ms": max(ms),
        }
    ms = [r.ms for r in rows]
    worst_ratio = max(solved, key=lambda r: r.picks / max(1, r.walked), default=None)
    unsolved = [r for r in rows if r.witness is not None]
    return {
        "tasks": len(rows),
        "solved": len(solved),
        "unsolved_feasible": sum(1 for r in unsolved if (r.witness or "").startswith("yes:")),
        "unsolved_detour": sum(1 for r in unsolved if (r.witness or "").startswith("yes,")),
        "unsolved_max_ms": max((r.ms for r in unsolved), default=0.0),
        "invalid": sum(1 for r in rows if r.errors),
        "picks": sum(r.picks for r in solved),
        "moves": walked,
        "goals": sum(r.goals for r in solved),
        "worst_pick_ratio": (
            [worst_ratio.name, worst_ratio.picks / max(1, worst_ratio.walked)]
            if worst_ratio
            else None
        ),
        "per_size": per_size,
        "median_ms": statistics.median(ms),
        "p95_ms": p95(ms),
        "max_ms": max(ms),
        "yardstick_ms": yard,
        "p95_ratio": p95(ms) / yard,
        "max_ratio": max(ms) / yard,
        "solved_p95_ms": p95([r.ms for r in solved]) if solved else None,
        "solved_max_ms": max((r.ms for r in solved), default=None),
    }


def report(s: dict[str, Any], rows: list[Row], bench: Bench, probes: list[float]) -> None:
    """The figures on standard output."""
    print(
        f"oos planner on random clients, real kinematics (LWR 4+ workspace model + KDL IK + "
        f"FCL); {s['tasks']} tasks; plans checked by the oracle (oos.sim.oracle)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; workspace model {bench.info.reason} in "
        f"{bench.load_s:.1f} s; speed probe {probes[0]:.1f} ms before, {probes[1]:.1f} ms after"
    )
    print()
    share = 100 * s["solved"] / s["tasks"]
    print(f"solved: {s['solved']} / {s['tasks']} ({share:.1f} %), invalid plans: {s['invalid']}")
    unsolved = s["tasks"] - s["solved"]
    if unsolved:
        print(
            f"without a valid plan: {unsolved}, answered in at most {s['unsolved_max_ms']:.0f} "
            f"ms; feasible (a witness plan with the real arm): {s['unsolved_feasible']} by their "
            f"walk, {s['unsolved_detour']} by their walk with a detour (regrasp); the others "
            "have no witness (below)"
        )
    ratio = s["picks"] / max(1, s["moves"])
    worst = s["worst_pick_ratio"]
    print(
        f"picks against moves (solved tasks): {s['picks']} picks for {s['moves']} moves "
        f"({ratio:.3f}x; {s['goals']} goals), worst task "
        + (f"{worst[0]} at {worst[1]:.2f}x" if worst else "-")
    )
    print()
    print("| size | tasks | solved | median ms | p95 ms | max ms |")
    print("| --- | --- | --- | --- | --- | --- |")
    for size, r in s["per_size"].items():
        print(
            f"| {size} | {r['tasks']} | {r['solved']} | {r['median_ms']:.2f} | "
            f"{r['p95_ms']:.2f} | {r['max_ms']:.2f} |"
        )
    print(
        f"| all | {s['tasks']} | {s['solved']} | {s['median_ms']:.2f} | {s['p95_ms']:.2f} | "
        f"{s['max_ms']:.2f} |"
    )
    print()
    yard = s["yardstick_ms"]
    print(
        f"yardstick (Table 1, N = 10, k = 9, forward): median {yard:.2f} ms of "
        f"{len(bench.yard_ms)} runs ({min(bench.yard_ms):.2f}-{max(bench.yard_ms):.2f})"
    )
    for what, key, target in (("p95", "p95_ratio", TARGET_P95), ("max", "max_ratio", TARGET_MAX)):
        verdict = "ok" if s[key] <= target else "MISSED"
        print(f"{what} / yardstick: {s[key]:.1f}x (target <= {target:.0f}x): {verdict}")
    if s["solved_p95_ms"] is not None and s["solved"] < s["tasks"]:
        print(
            f"solved tasks alone: p95 {s['solved_p95_ms']:.2f} ms = "
            f"{s['solved_p95_ms'] / yard:.1f}x, max {s['solved_max_ms']:.2f} ms = "
            f"{s['solved_max_ms'] / yard:.1f}x"
        )
    print()
    print("slowest tasks (rerun one with --only NAME, look into it with --profile NAME):")
    print("| task | ms | expansions | picks | moves | goals | result |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    shown = sorted(rows, key=lambda r: -r.ms)[:10]
    shown += [r for r in rows if r.witness is not None and r not in shown]
    for r in shown:
        result = "valid" if r.witness is None else (r.failure or "?")
        print(
            f"| {r.name} | {r.ms:.1f} | {r.expansions} | {r.picks} | {r.walked} | {r.goals} | "
            f"{result} |"
        )
    unsolved = [r for r in rows if r.witness is not None]
    if unsolved:
        print()
        print("without a valid plan: is the walk that made the goals a plan with the real arm?")
        for r in unsolved:
            print(f"- {r.name}: {r.witness}")


def histogram(rows: list[Row], yard: float, path: Path) -> None:
    """Planning times, log-x, one colour per size, the yardstick and its 3x and 10x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    sizes = sorted({r.size for r in rows})
    lo = min(min(r.ms for r in rows), yard) * 0.8
    hi = max(max(r.ms for r in rows), 10 * yard) * 1.25
    bins = np.logspace(math.log10(lo), math.log10(hi), 40).tolist()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.hist(
        [[r.ms for r in rows if r.size == n] for n in sizes],
        bins=bins,
        stacked=True,
        label=[f"{n} modules ({sum(1 for r in rows if r.size == n)})" for n in sizes],
    )
    for f, style in ((1, "-"), (TARGET_P95, "--"), (TARGET_MAX, ":")):
        ax.axvline(f * yard, color="black", linestyle=style, linewidth=1)
        ax.text(f * yard, ax.get_ylim()[1] * 0.95, f" {f:g}x", fontsize=8, va="top")
    unsolved = [r.ms for r in rows if not r.solved or r.errors]
    if unsolved:
        ax.plot(unsolved, [0.3] * len(unsolved), "rx", label=f"no valid plan ({len(unsolved)})")
    ax.set_xscale("log")
    ax.set_xlabel("planning time, ms (log); lines: Table 1 N=10 k=9 cell, 3x, 10x")
    ax.set_ylabel("tasks")
    ax.set_title(f"oos planner, {len(rows)} random tasks, real LWR 4+ kinematics")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=200, help="number of tasks (200)")
    parser.add_argument("--seed", type=int, default=1, help="run seed (1)")
    parser.add_argument("--sizes", type=_ints, default=list(SIZES), help="client sizes")
    parser.add_argument("--moves", type=_ints, default=list(MOVES), help="moves per task, k")
    parser.add_argument("--limit", type=float, default=None, help="seconds per task")
    parser.add_argument(
        "--arm-walk", action="store_true", help="walks of moves the real arm can make (-arm)"
    )
    parser.add_argument("--only", default=None, help="run only this task (a NAME)")
    parser.add_argument("--profile", default=None, help="profile this task (a NAME)")
    parser.add_argument("--write", type=Path, default=None, help="write the scenarios here")
    parser.add_argument("--db", type=Path, default=None, help="workspace model cache")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    parser.add_argument("--png", type=Path, default=ROOT / "out" / "bench" / "random_tasks.png")
    args = parser.parse_args()

    bench = Bench(args.db)
    limits = Limits(max_seconds=args.limit) if args.limit else None
    if args.profile:
        from plan_profile import profile_task

        profile_task(make_task(args.profile, bench.kin), bench.kin, bench.arm, limits)
        return
    names = (
        [args.only]
        if args.only
        else task_names(args.tasks, args.seed, args.sizes, args.moves, args.arm_walk)
    )
    if args.write:
        for n in names:
            write_scenario(make_task(n, bench.kin).doc, args.write / f"{n}.yaml")
    # Warm up (imports, first C++ calls), then keep what is loaded out of the collector.
    bench.run(task_name(30, 3, 0), limits)
    gc.freeze()
    probes = [speed_probe_ms()]
    bench.yardstick(3)
    rows: list[Row] = []
    t0 = time.perf_counter()
    for i, n in enumerate(names, start=1):
        rows.append(bench.run(n, limits))
        if i % 10 == 0 or i == len(names):
            bench.yardstick(3)
            bad = sum(1 for r in rows if not r.solved or r.errors)
            print(
                f"[{i}/{len(names)}] {time.perf_counter() - t0:.0f} s, {bad} without a valid "
                f"plan; last {n}: {rows[-1].ms:.1f} ms",
                file=sys.stderr,
                flush=True,
            )
    bench.yardstick(3)
    probes.append(speed_probe_ms())
    s = summary(rows, statistics.median(bench.yard_ms))
    report(s, rows, bench, probes)
    if len(rows) > 1:
        histogram(rows, s["yardstick_ms"], args.png)
        print(f"\nhistogram: {args.png}")
    if args.json:
        print(json.dumps({**s, "seed": args.seed, "speed_probe_ms": probes,
                          "rows": [asdict(r) for r in rows]}))  # fmt: skip


if __name__ == "__main__":
    main()
