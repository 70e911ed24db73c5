"""The classical planner's side of bench/other_planners.py: pyperplan in a child process.

Per problem the runner writes the PDDL files (bench/pddl_encoding.py), runs each pyperplan
configuration on them in a child process (`python bench/classical_runner.py --worker`,
killed after the time limit, memory limited), and checks every plan it returns
(bench/plan_checks.py). The time is parse + ground + search inside the child (interpreter
start-up excluded; one run per problem, not a median).
"""

from __future__ import annotations

import importlib
import json
import logging
import resource
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pddl_encoding import encode, write_pddl
from plan_checks import replay_oos, replay_strips, to_oos_steps

from oos.executive.scenario.loader import parse_scenario
from oos.executive.scenario.writer import stack_scenario

CONFIGS: dict[str, tuple[str, str | None, str]] = {
    "gbf-hff": ("gbf", "hff", "pyperplan GBFS+hFF"),
    "ehs-hff": ("ehs", "hff", "pyperplan EHC+hFF"),
    "gbf-hadd": ("gbf", "hadd", "pyperplan GBFS+hadd"),
    "bfs-blind": ("bfs", None, "pyperplan BFS (blind)"),
}
"""`--configs` names -> (pyperplan search, heuristic, column title)."""
WORKER_MEMORY_MB = 4096
"""Address-space limit of a pyperplan child, so a long search cannot exhaust the machine."""
INSTALL_HINT = f"{sys.executable} -m pip install pyperplan  (pure Python, from PyPI)"

Problem = tuple[int, int, bool]
"""A stack problem: `stack_scenario(N, k, reversed)`."""


def problem_name(p: Problem) -> str:
    """The scenario's own name, e.g. stack-10-move-3-reversed."""
    name: str = stack_scenario(*p)["name"]
    return name


def run_classical(
    problems: Sequence[Problem], configs: Sequence[str], timeout: float, grid: str, keep: Path
) -> dict[tuple[Problem, str], dict[str, Any]]:
    """Every configuration on every problem, each plan checked twice (bench/plan_checks.py);
    the PDDL files go to `keep`."""
    rows: dict[tuple[Problem, str], dict[str, Any]] = {}
    for p in problems:
        doc = stack_scenario(*p)
        sc = parse_scenario(doc)
        enc = encode(sc, grid)
        files = write_pddl(enc, keep)
        for cfg in configs:
            r = run_pyperplan(files, cfg, timeout)
            if r.get("plan") is not None:
                r["strips_replay"] = replay_strips(enc, r["plan"])
                r["oos_replay"] = replay_oos(doc, to_oos_steps(enc, sc, r["plan"]))
                r["steps"] = len(r.pop("plan"))
            r["actions"] = len(enc.actions)
            rows[(p, cfg)] = r
            print(f"  {problem_name(p)} {cfg}: {classical_cell(r)}", file=sys.stderr, flush=True)
    return rows


def classical_cell(r: dict[str, Any]) -> str:
    """One pyperplan table cell: total ms (plan length), or why there is none."""
    if r.get("timeout"):
        return "timeout"
    if "error" in r:
        return str(r["error"])
    if r.get("steps") is None:
        return f"no plan ({r['total_ms']:.0f} ms)"
    return f"{r['total_ms']:.0f} ({r['steps']})"


def run_pyperplan(files: tuple[Path, Path], config: str, timeout: float) -> dict[str, Any]:
    """One pyperplan configuration on the PDDL `files` in a child process, killed after
    `timeout` seconds (what it printed until then is kept)."""
    search, heuristic, _ = CONFIGS[config]
    job = {"domain": str(files[0]), "problem": str(files[1]), "search": search,
           "heuristic": heuristic}  # fmt: skip
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(
            [sys.executable, __file__, "--worker"],
            input=json.dumps(job),
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired as e:
        partial = e.stdout.decode() if isinstance(e.stdout, bytes) else e.stdout or ""
        out = _merge_lines(partial)
        out.update(timeout=True, wall_ms=(time.perf_counter() - t0) * 1e3)
        return out
    out = _merge_lines(proc.stdout)
    out.update(timeout=False, wall_ms=(time.perf_counter() - t0) * 1e3)
    if proc.returncode != 0 or "total_ms" not in out:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        out.setdefault("error", f"pyperplan failed: {tail}")
    return out


def _merge_lines(stdout: str) -> dict[str, Any]:
    """The child's JSON lines (after grounding, after the search) as one dict."""
    out: dict[str, Any] = {}
    for line in stdout.splitlines():
        if line.startswith("{"):
            out.update(json.loads(line))
    return out


def worker_main() -> None:
    """Child process: read a job (JSON on stdin), run pyperplan, print a JSON result.
    Runs in its own process (`classical_runner.py --worker`) so the parent can enforce the
    time limit by killing it."""
    job = json.loads(sys.stdin.read())
    limit = WORKER_MEMORY_MB * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    planner = importlib.import_module("pyperplan.planner")
    parser_mod = importlib.import_module("pyperplan.pddl.parser")
    grounding = importlib.import_module("pyperplan.grounding")
    expanded: list[int] = []
    _capture_expansions(expanded)
    t0 = time.perf_counter()
    parser = parser_mod.Parser(job["domain"], job["problem"])
    problem = parser.parse_problem(parser.parse_domain())
    t1 = time.perf_counter()
    task = grounding.ground(problem)
    t2 = time.perf_counter()
    grounded = {"parse_ms": (t1 - t0) * 1e3, "ground_ms": (t2 - t1) * 1e3,
                "operators": len(task.operators), "facts": len(task.facts)}  # fmt: skip
    print(json.dumps(grounded), flush=True)  # the parent keeps this line on a timeout
    search = planner.SEARCHES[job["search"]]
    try:
        if job["heuristic"] is None:
            plan = search(task)
        else:
            plan = search(task, planner.HEURISTICS[job["heuristic"]](task))
    except MemoryError:
        print(json.dumps({"error": f"out of memory ({WORKER_MEMORY_MB} MB)"}))
        return
    t3 = time.perf_counter()
    names = None if plan is None else [op.name for op in plan]
    result = {
        "search_ms": (t3 - t2) * 1e3,
        "total_ms": (t3 - t0) * 1e3,
        "expansions": expanded[-1] if expanded else None,
        "plan": names,
        "pyperplan_replay": None if plan is None else _replay_task(task, plan),
    }
    print(json.dumps(result), flush=True)


def _capture_expansions(out: list[int]) -> None:
    """pyperplan reports its expansion count only by logging ("N Nodes expanded")."""

    class Grab(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            msg = record.getMessage()
            if msg.endswith("Nodes expanded"):
                out.append(int(msg.split()[0]))

    root = logging.getLogger()
    root.setLevel(logging.INFO)
    root.handlers = [Grab()]


def _replay_task(task: Any, plan: Sequence[Any]) -> bool:
    """pyperplan's own task model applies the plan and tests the goal."""
    state = task.initial_state
    for op in plan:
        if not op.applicable(state):
            return False
        state = op.apply(state)
    return bool(task.goal_reached(state))


if __name__ == "__main__":
    if sys.argv[1:] == ["--worker"]:
        worker_main()
    else:
        print("bench/classical_runner.py runs pyperplan for bench/other_planners.py: run that.")
