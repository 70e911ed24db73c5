"""The paper's stack problems (section 7) solved by a classical planner and by ours, same run.

A comparison with another planner on the same problems, measured in the same run (the
figures are in docs/performance.md). The paper compared its HTN planner with Metric-FF
("1 to 60 seconds for comparable problem sizes"); here the classical planner is pyperplan
(pure Python STRIPS: greedy best-first search with the FF heuristic hFF, like Metric-FF;
optionally FF-style enforced hill-climbing, hadd, blind search). Per problem of
`executive.scenario.writer.stack_scenario(N, k, reverse)` it prints:

- oos, real kinematics: `plan_goals` with a fresh `ArmKinematics(arm, model)` per run over
  the LWR 4+ workspace model from `kin_core.workspace.load_or_build`, exactly as
  bench/paper_tables.py times it (median of `--repeats`, round-robin, parse not timed);
- oos, symbolic: the same `plan_goals` with kinematics that accept every pose and face
  (`executive.domain.kinematics.SymbolicKinematics`: `reaches` is always
  true, so the planner never moves the servicer and no IK runs). This is the like-for-like
  column: pyperplan sees no kinematics either. (tests/executive/fake_kinematics.py is not
  used: it is a geometric stand-in for the arm's reach, not "no kinematics", and it makes
  the planner add position_servicer steps.)
- pyperplan (bench/classical_runner.py): wall time of parse + ground + search inside a
  child process (interpreter start-up excluded; one run per problem, not a median), the
  plan length, or "timeout" after `--timeout` seconds. pyperplan is pure Python like oos,
  so the language is the same on both sides; Metric-FF is C, so the paper's 1-60 s is not
  comparable in absolute terms, only in kind.

The PDDL model, what it leaves out and its grid are described in bench/pddl_encoding.py;
how every plan (pyperplan's and ours) is checked, in bench/plan_checks.py. The counts of
those checks are printed under the table.

Run: .venv/bin/python bench/other_planners.py [--blocks 10,12] [--moves 1,3] [--timeout S]
     [--configs gbf-hff,ehs-hff,gbf-hadd,bfs-blind] [--repeats R] [--grid plane|slab]
     [--pddl-dir DIR] [--no-real] [--json]
Without pyperplan it prints how to install it and exits 0.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from classical_runner import (
    CONFIGS,
    INSTALL_HINT,
    Problem,
    classical_cell,
    problem_name,
    run_classical,
)
from paper_tables import KinFactory, time_plan, timed_rounds
from plan_checks import replay_oos

from oos import kin_core
from oos.data import ARMS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.kinematics import SymbolicKinematics
from oos.executive.scenario.writer import stack_scenario
from oos.kin_core import workspace

BLOCKS = (10, 12, 14, 16, 20)
MOVES = (1, 3, 6, 9)
DEFAULT_BLOCKS = (10, 20)
DEFAULT_MOVES = (1, 3, 6, 9)
"""The default subset, N = 10, 20 with every k and both orders (16 problems), takes about
2 minutes on 2 cores; the paper's full grid (`--blocks 10,12,14,16,20`) about 3.5."""


def real_kinematics(db: Path | None) -> tuple[KinFactory, str]:
    """A factory of fresh `ArmKinematics` over the LWR 4+ workspace model (loaded once),
    as bench/paper_tables.py does, and a note on where the model came from."""
    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    t0 = time.perf_counter()
    model, info = workspace.load_or_build(arm, db or workspace.default_db_path())
    note = f"workspace model {info.reason} in {time.perf_counter() - t0:.1f} s"
    return (lambda: ArmKinematics(arm, model)), note


def time_ours(
    problems: Sequence[Problem], kin: KinFactory, repeats: int
) -> dict[Problem, dict[str, Any]]:
    """Median wall time of `plan_goals` per problem over `repeats` round-robin rounds, as
    bench/paper_tables.py times it; the plan's length and its oos replay."""
    time_plan(stack_scenario(10, 3, True), kin)  # warm-up: imports, first C++ calls
    times, first = timed_rounds(problems, kin, repeats)
    rows = {}
    for p in problems:
        out = first[p]
        steps = out.steps or []
        rows[p] = {
            "median_ms": statistics.median(times[p]),
            "ok": out.ok,
            "steps": len(steps),
            "picks": sum(1 for s in steps if s["op"] == "pick"),
            "failure": out.failure,
            "replay": replay_oos(stack_scenario(*p), steps) if out.ok else out.failure,
        }
    return rows


def _ours_cell(r: dict[str, Any] | None) -> str:
    if r is None:
        return "-"
    if not r["ok"]:
        return f"no plan: {r['failure']}"
    return f"{r['median_ms']:.2f} ({r['steps']})"


@dataclass
class Results:
    """Everything one run measured, for the table and the JSON line."""

    problems: list[Problem]
    configs: list[str]
    real: dict[Problem, dict[str, Any]] | None
    sym: dict[Problem, dict[str, Any]]
    classical: dict[tuple[Problem, str], dict[str, Any]]
    real_note: str
    elapsed_s: float


def print_table(res: Results) -> None:
    """The markdown table: one row per problem, ms (plan length in steps); the last two
    columns are the size of the PDDL task and pyperplan's parse + ground time in the
    first configuration's run (the same files for every configuration)."""
    titles = ["oos real kin. ms (steps)", "oos symbolic ms (steps)"]
    titles += [f"{CONFIGS[c][2]} ms (steps)" for c in res.configs]
    titles += ["PDDL actions", "of which parse + ground ms"]
    print("| problem | " + " | ".join(titles) + " |")
    print("| --- |" + " --- |" * len(titles))
    for p in res.problems:
        cells = [_ours_cell(res.real.get(p) if res.real else None), _ours_cell(res.sym[p])]
        cells += [classical_cell(res.classical[(p, c)]) for c in res.configs]
        first = res.classical[(p, res.configs[0])]
        prep = first.get("parse_ms", 0.0) + first.get("ground_ms", 0.0)
        cells += [str(first["actions"]), f"{prep:.0f}" if "ground_ms" in first else "-"]
        print(f"| {problem_name(p)} | " + " | ".join(cells) + " |")


def _parse_list(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in text.split(",") if x)


def _args() -> argparse.Namespace:
    doc = __doc__ or ""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--blocks", type=_parse_list, default=DEFAULT_BLOCKS,
                        help=f"N values, comma separated (default {DEFAULT_BLOCKS}; "
                             f"the paper: {BLOCKS})")  # fmt: skip
    parser.add_argument("--moves", type=_parse_list, default=DEFAULT_MOVES,
                        help=f"k values (default {DEFAULT_MOVES}; the paper: {MOVES})")  # fmt: skip
    parser.add_argument("--orders", choices=("both", "forward", "reversed"), default="both")
    parser.add_argument("--timeout", type=float, default=60.0, help="s per pyperplan run")
    parser.add_argument("--configs", default="gbf-hff",
                        help=f"pyperplan configurations: {','.join(CONFIGS)}")  # fmt: skip
    parser.add_argument("--repeats", type=int, default=5, help="oos runs per problem (median)")
    parser.add_argument("--grid", choices=("plane", "slab"), default="plane")
    parser.add_argument("--pddl-dir", type=Path, default=None, help="keep the PDDL files here")
    parser.add_argument("--db", type=Path, default=None, help="workspace model cache")
    parser.add_argument("--no-real", action="store_true", help="skip the real kinematics")
    parser.add_argument("--json", action="store_true", help="print a JSON line last")
    return parser.parse_args()


def main() -> None:
    args = _args()
    configs = [c for c in args.configs.split(",") if c]
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown or not configs:
        raise SystemExit(f"--configs: give some of {list(CONFIGS)} (unknown: {unknown})")
    if importlib.util.find_spec("pyperplan") is None:
        print("pyperplan is not installed, so there is no classical planner to compare with.")
        print(f"Install it with: {INSTALL_HINT}")
        print("Note: skipped, nothing measured.")
        if args.json:
            print(json.dumps({"skipped": "pyperplan not installed"}))
        return
    orders = {"both": (False, True), "forward": (False,), "reversed": (True,)}[args.orders]
    problems = [(n, k, rev) for rev in orders for n in args.blocks for k in args.moves if k < n]
    t_start = time.perf_counter()
    factory: KinFactory | None = None
    real_note = "real kinematics skipped (--no-real)"
    if not args.no_real:
        factory, real_note = real_kinematics(args.db)
    real = time_ours(problems, factory, args.repeats) if factory else None
    sym = time_ours(problems, SymbolicKinematics, args.repeats)
    with tempfile.TemporaryDirectory(prefix="oos-pddl-") as tmp:
        folder = args.pddl_dir or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        classical = run_classical(problems, configs, args.timeout, args.grid, folder)
    res = Results(problems, configs, real, sym, classical, real_note,
                  time.perf_counter() - t_start)  # fmt: skip
    report(args, res)
    if args.json:
        print(json.dumps(_json(args, res)))


def report(args: argparse.Namespace, res: Results) -> None:
    """Prints the header, the table and the plan checks."""
    print(
        f"oos planner (median of {args.repeats} runs) vs pyperplan (one run, limit "
        f"{args.timeout:.0f} s, parse + ground + search), same stack problems, ms (plan steps)"
    )
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}; {res.real_note}; PDDL grid {args.grid}"
    )
    print()
    print_table(res)
    print()
    solved = [r for r in res.classical.values() if "steps" in r]
    strips_ok = sum(1 for r in solved if r["strips_replay"] is None)
    oos_ok = sum(1 for r in solved if r["oos_replay"] is None)
    own_ok = sum(1 for r in solved if r["pyperplan_replay"])
    print(
        f"pyperplan plans: {len(solved)} of {len(res.classical)} runs found one; valid on "
        f"the encoding's STRIPS semantics: {strips_ok}, on pyperplan's task model: {own_ok}, "
        f"as oos steps through executive.domain.operators (symbolic kinematics): {oos_ok}"
    )
    for (p, cfg), r in res.classical.items():
        for key in ("strips_replay", "oos_replay"):
            if r.get(key):
                print(f"  {problem_name(p)} {cfg} {key}: {r[key]}")
    ours = [r for table in (res.real or {}, res.sym) for r in table.values()]
    print(
        f"oos plans: {sum(1 for r in ours if r['replay'] is None)} of {len(ours)} valid "
        "as replayed through the operators (symbolic kinematics)"
    )
    print(
        "The paper (section 7; docs/performance.md): its HTN planner took 2.2-22.6 ms "
        "(Table 1) and 2.0-1429 ms, one 21 s outlier (Table 2); Metric-FF took 1 to 60 s "
        "on comparable problems."
    )
    print(f"whole run: {res.elapsed_s:.1f} s")


def _json(args: argparse.Namespace, res: Results) -> dict[str, Any]:
    """The JSON line: per problem the oos rows and every pyperplan run."""
    results = []
    for p in res.problems:
        n, k, rev = p
        row: dict[str, Any] = {"scenario": problem_name(p), "blocks": n, "move": k,
                               "reversed": rev, "oos_symbolic": res.sym[p]}  # fmt: skip
        if res.real:
            row["oos_real"] = res.real[p]
        row["pyperplan"] = {c: res.classical[(p, c)] for c in res.configs}
        results.append(row)
    return {"repeats": args.repeats, "timeout_s": args.timeout, "grid": args.grid,
            "cpu_count": os.cpu_count(), "elapsed_s": res.elapsed_s,
            "results": results}  # fmt: skip


if __name__ == "__main__":
    main()
