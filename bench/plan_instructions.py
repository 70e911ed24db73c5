"""Instructions per plan of the paper's stack cells, counted by callgrind: the planner's work
as a figure that does not drift with the machine's speed (its wall speed drifts, here by up
to 2.5x between sessions, far more than a code change of a few per cent).

The cells are those of bench/paper_tables.py: Tables 1 and 2 (N = 10 ... 20 modules, k = 1,
3, 6, 9 moves, same and reversed order), N = 100 and 1000 with k = 9, and N = 100 with k =
25 and 50. Each cell is planned once to warm up the workspace model's shared tables (as in
paper_tables.py, where they are loaded once), then `--repeats` more times with a fresh state
and a fresh `ArmKinematics`; the figure is the instructions of those plans divided by their
number, `plan_goals` and all it calls (kinematics, the C++ core) included. Every repeat must
give the warm-up's plan.

How a cell is counted: its repeats run inside one `functools.reduce` call, and callgrind
runs with `--collect-atstart=no --toggle-collect=functools_reduce
--dump-after=functools_reduce`, so it counts only inside that call and writes one profile
per cell (the planner itself never calls `reduce`, which would toggle counting off). The
profiles are kept with `--keep DIR`, for `callgrind_annotate DIR/<tree>/cg.out.<n>`.

The same tree and cells give the same counts, to the instruction: the worker runs with
PYTHONHASHSEED=0, and before each cell the heap is collected and frozen (`gc.freeze`), so
the collector's passes inside a cell depend on what that cell allocates, not on when the
cells before it left the collector (otherwise one pass more or less moves a cell by up to
5 %). What the cells before it left in the shared tables still counts (a cell moves by up
to 0.4 % with the set of cells run), so compare two trees in one run, over the same cells.

The search's time limit is lifted for the count (`Limits(max_seconds=...)`, the expansion
limit stays the planner's): under callgrind a plan runs some 50 times slower, and a search
pass stopped by its share of the time (`planner.PASS_SHARES`) would hand on to the next pass
and count work that a plan at full speed never does.

With `--baseline PATH` (another checkout with its own `.venv`, e.g. the code before a
change), the same cells are counted for that tree in the same run, and each cell shows the
ratio to it and whether the plans are the same; the summary is the mean and worst ratio over
the Table 1-2 cells, and over the larger cells apart. A checkout of the layout before the
`oos` package (python/executive, python/kin_core, data/arms) is read too.

Needs valgrind (callgrind). The two trees are counted at once (instruction counts do not
depend on the load); the full set takes some minutes per tree.

Run: .venv/bin/python bench/plan_instructions.py [--repeats R] [--cells 10x9,10x9r,...]
     [--baseline PATH] [--keep DIR] [--db PATH] [--json]
"""

from __future__ import annotations

import argparse
import functools
import gc
import hashlib
import importlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = (10, 12, 14, 16, 20)
MOVES = (1, 3, 6, 9)
Cell = tuple[int, int, bool]
TABLE_CELLS: list[Cell] = [(n, k, rev) for rev in (False, True) for n in BLOCKS for k in MOVES]
LARGE_CELLS: list[Cell] = [(n, 9, rev) for rev in (False, True) for n in (100, 1000)] + [
    (100, k, rev) for rev in (False, True) for k in (25, 50)
]
UNTIMED = 1e6
"""The search's time limit for a count, s: never reached (the expansion limit stays)."""
TOGGLE = "functools_reduce"
"""The C function of `functools.reduce`, inside which callgrind counts."""


def cell_name(c: Cell) -> str:
    """`10x3` (N = 10, k = 3, same order) or `10x3r` (reversed)."""
    return f"{c[0]}x{c[1]}" + ("r" if c[2] else "")


def parse_cell(text: str) -> Cell:
    """The cell `cell_name` wrote."""
    m = re.fullmatch(r"(\d+)x(\d+)(r?)", text.strip())
    if m is None:
        raise argparse.ArgumentTypeError(f"cell {text!r}: expected NxK or NxKr, e.g. 10x9r")
    return int(m[1]), int(m[2]), m[3] == "r"


# -- the worker: runs under callgrind, with the measured tree's own Python -----------------
def _planner(root: Path) -> tuple[Any, ...]:
    """The measured tree's entry points: (load_arm, load_or_build, default_db_path,
    ArmKinematics, plan_goals, Limits, parse_scenario, stack_scenario, arm file), from its
    `oos` package or from the layout before it (python/executive, python/kin_core)."""
    packaged = (root / "python" / "oos").is_dir()
    if not packaged:
        sys.path.insert(0, str(root / "python"))

    def mod(name: str) -> Any:
        return importlib.import_module(("oos." if packaged else "") + name)

    workspace = mod("kin_core.workspace")
    arm_file = mod("data").ARMS / "lwr4.yaml" if packaged else root / "data/arms/lwr4.yaml"
    return (
        mod("kin_core").load_arm,
        workspace.load_or_build,
        workspace.default_db_path,
        mod("executive.domain.arm_kinematics").ArmKinematics,
        mod("executive.domain.planner").plan_goals,
        mod("executive.htn").Limits,
        mod("executive.scenario.loader").parse_scenario,
        mod("executive.scenario.writer").stack_scenario,
        arm_file,
    )


def counted(plan_goals: Any, limits: Any, states: Any, kins: Any, steps: Any) -> int:
    """Plan each of `states` with its own of `kins`, all inside one `functools.reduce` call
    (the span callgrind counts): how many plans were `steps`."""

    def plan(same: int, i: int) -> int:
        got = plan_goals(states[i].state, states[i].goals, kins[i], limits)
        return same + int(got.steps == steps)

    total: int = functools.reduce(plan, range(len(states)), 0)
    return total


def worker(root: Path, cells: Sequence[Cell], repeats: int, db: Path | None) -> None:
    """Plan every cell: a warm-up, then its repeats inside one `functools.reduce` call (the
    span callgrind counts); one JSON line per cell on stdout (plan length, expansions, a
    digest of the steps)."""
    (load_arm, load_or_build, default_db, ArmKinematics, plan_goals, Limits, parse, stack,
     arm_file) = _planner(root)  # fmt: skip
    arm = load_arm(arm_file)
    model, _ = load_or_build(arm, db or default_db())
    limits = Limits(max_seconds=UNTIMED)
    prepared = []
    for c in cells:
        states = [parse(stack(*c), f"<{cell_name(c)}>") for _ in range(repeats + 1)]
        kins = [ArmKinematics(arm, model) for _ in range(repeats + 1)]
        first = plan_goals(states[0].state, states[0].goals, kins[0], limits)
        if first.steps is None:
            raise SystemExit(f"{cell_name(c)}: no plan ({first.failure})")
        prepared.append((c, states, kins, first))
    for c, states, kins, first in prepared:
        # Each cell from the same start: what is loaded is frozen (out of the collector's
        # way, as in paper_tables.py) and the collector's counts are at zero, so its passes
        # inside the count depend only on what the cell allocates.
        gc.collect()
        gc.freeze()
        if counted(plan_goals, limits, states[1:], kins[1:], first.steps) != repeats:
            raise SystemExit(f"{cell_name(c)}: a repeat gave another plan")
        digest = hashlib.sha256(json.dumps(first.steps, sort_keys=True).encode()).hexdigest()
        line = {"cell": cell_name(c), "steps": len(first.steps), "expansions": first.expansions}
        print(json.dumps(line | {"plan": digest[:16]}), flush=True)


# -- the driver -------------------------------------------------------------------------
def python_of(tree: Path) -> Path:
    """The tree's own interpreter, `.venv/bin/python`."""
    py = tree / ".venv" / "bin" / "python"
    if not py.exists():
        raise SystemExit(f"{tree}: no .venv/bin/python (a checkout with its own venv)")
    return py


def start(tree: Path, out: Path, cells: Sequence[Cell], repeats: int, db: Path | None) -> Any:
    """callgrind over the worker of `tree`, its profiles in `out`: the running process."""
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        "valgrind",
        "--tool=callgrind",
        "--collect-atstart=no",
        f"--toggle-collect={TOGGLE}",
        f"--dump-after={TOGGLE}",
        f"--callgrind-out-file={out / 'cg.out'}",
        str(python_of(tree)),
        str(Path(__file__).resolve()),
        "--worker",
        str(tree),
        "--repeats",
        str(repeats),
        "--cells",
        ",".join(cell_name(c) for c in cells),
    ] + (["--db", str(db)] if db else [])
    env = dict(os.environ, PYTHONHASHSEED="0", OPENBLAS_NUM_THREADS="1")
    log = open(out / "log", "w")  # noqa: SIM115 (closed with the process, in collect)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True, env=env)


def collect(proc: Any, out: Path, cells: Sequence[Cell], repeats: int) -> dict[str, Any]:
    """Per cell of a finished worker: instructions per plan, and its JSON line."""
    stdout, _ = proc.communicate()
    if proc.returncode != 0:
        tail = (out / "log").read_text(errors="replace")[-2000:]
        raise SystemExit(f"worker in {out} failed ({proc.returncode}):\n{stdout}{tail}")
    lines = [json.loads(x) for x in stdout.splitlines() if x.startswith("{")]
    totals = []
    dumps = sorted(out.glob("cg.out.*"), key=lambda p: int(p.name.rsplit(".", 1)[1]))
    for p in dumps:
        m = re.search(r"^summary: (\d+)", p.read_text(errors="replace"), re.M)
        if m and int(m[1]) > 0:
            totals.append(int(m[1]))
    if len(lines) != len(cells) or len(totals) < len(cells):
        raise SystemExit(f"{out}: {len(lines)} cells planned, {len(totals)} profiles")
    per = totals[-len(cells) :]  # earlier ones: a `reduce` while importing
    return {
        ln["cell"]: ln | {"instructions": t // repeats} for ln, t in zip(lines, per, strict=True)
    }


def summary(ratios: dict[str, float], names: Sequence[str]) -> dict[str, float]:
    """Mean and worst ratio over the cells `names` that were counted."""
    got = [ratios[n] for n in names if n in ratios]
    return {"mean": sum(got) / len(got), "worst": max(got)} if got else {}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="plans counted per cell")
    ap.add_argument("--cells", help="comma-separated NxK / NxKr (default: all)")
    ap.add_argument("--baseline", type=Path, help="another checkout (with .venv) to compare")
    ap.add_argument("--keep", type=Path, help="keep the callgrind profiles in this folder")
    ap.add_argument("--db", type=Path, help="workspace model cache (default: the usual one)")
    ap.add_argument("--json", action="store_true", help="a machine-readable last line")
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    cells = (
        [parse_cell(x) for x in args.cells.split(",")] if args.cells else TABLE_CELLS + LARGE_CELLS
    )
    if args.worker:
        worker(args.worker, cells, args.repeats, args.db)
        return
    if shutil.which("valgrind") is None:
        raise SystemExit("plan_instructions: needs valgrind (callgrind) on PATH")
    trees = {"current": ROOT} | ({"baseline": args.baseline.resolve()} if args.baseline else {})
    keep = args.keep or Path(tempfile.mkdtemp(prefix="plan_instructions-"))
    procs = {k: start(t, keep / k, cells, args.repeats, args.db) for k, t in trees.items()}
    got = {k: collect(p, keep / k, cells, args.repeats) for k, p in procs.items()}
    if not args.keep:
        shutil.rmtree(keep)
    report(got, cells, args.repeats, args.json)


def report(got: dict[str, Any], cells: Sequence[Cell], repeats: int, as_json: bool) -> None:
    """The table: per cell instructions per plan, expansions, and against the baseline the
    ratio and whether the plan is the same; then mean and worst ratios."""
    cur, base = got["current"], got.get("baseline")
    print(f"instructions per plan (callgrind, {repeats} plans per cell)")
    head = f"{'cell':>8} {'current':>12} {'exp':>5}"
    print(head + (f" {'baseline':>12} {'exp':>5} {'ratio':>8} plan" if base else ""))
    ratios: dict[str, float] = {}
    for c in cells:
        n = cell_name(c)
        row = f"{n:>8} {cur[n]['instructions']:>12,} {cur[n]['expansions']:>5}"
        if base:
            b = base[n]
            ratios[n] = cur[n]["instructions"] / b["instructions"]
            same = "same" if cur[n]["plan"] == b["plan"] else "DIFFERENT"
            row += f" {b['instructions']:>12,} {b['expansions']:>5} {ratios[n]:>8.4f} {same}"
        print(row)
    table = summary(ratios, [cell_name(c) for c in TABLE_CELLS])
    large = summary(ratios, [cell_name(c) for c in LARGE_CELLS])
    for label, s in (("Tables 1-2", table), ("larger cells", large)):
        if s:
            print(f"{label}: mean ratio {s['mean']:.4f}, worst {s['worst']:.4f}")
    if as_json:
        print(json.dumps({"cells": got, "ratios": ratios, "table": table, "large": large}))


if __name__ == "__main__":
    main()
