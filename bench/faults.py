"""Fault campaign: the executive, the arm stub and two link relays as real processes (arm at
speed 0) under seeded random mixes of faults; every run must end clean.

Each run mixes 2 or 3 fault kinds (bench/campaign/mix.py: operator failures, jammed locks,
ungraspable faces, arm link drops and fades, arm crashes and kills, executive kill -9,
ground blackouts (cut or fade), delayed / duplicated / reordered feedback, clock skew on
the arm, CPU starvation, a late BUSY followed by an abort, oversized, malformed and resent
telecommands) on a small scenario, runs it (campaign/run.py) and checks it
(campaign/checks.py): the goal reached or a safe hold with a reason, the arm's true world
without invariant violations, no telemetry gap, no operator twice, every telecommand
answered.

Prints a table (faults by kind, outcomes, replans, time to recover), writes
OUT/results.json (every run's mix and findings; `--only I` reruns run I of the same seed)
and OUT/faults.png; the logs of runs that were not clean stay in OUT/runs/<I>/logs.
Exit status 0 when every run was clean, 1 otherwise.

Run: .venv/bin/python bench/faults.py --runs 200 --seed 1 [--jobs 2] [--out out/faults]
Smoke (CI): .venv/bin/python bench/faults.py --runs 10 --seed 1 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import statistics
import sys
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import FrameType
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from campaign.checks import NAMES as CHECKS
from campaign.mix import KINDS, Mix, draw
from campaign.run import INTERRUPTED, Config, Outcome, Run, kinematics

from oos.data import SCENARIOS
from oos.executive.domain.planner import plan_scenario
from oos.executive.scenario.loader import load_scenario

SCENARIO_FILES = ("stack-10-move-1.yaml", "stack-10-move-3.yaml")


def plans() -> dict[str, list[dict[str, Any]]]:
    """Each scenario's plan from its start (the mixes pick commands, faces and locks in it);
    builds the workspace model into the cache on first use."""
    out = {}
    for name in SCENARIO_FILES:
        path = str(SCENARIOS / name)
        sc = load_scenario(path)
        outcome = plan_scenario(sc, kinematics(path))
        if outcome.steps is None:
            raise SystemExit(f"{path}: no plan: {outcome.failure}")
        out[path] = outcome.steps
    return out


def one(mix: Mix, out: Path, cfg: Config, keep: bool) -> Outcome:
    work = out / "runs" / str(mix.index)
    if work.exists():
        shutil.rmtree(work)
    result = Run(mix, work, cfg).run()
    if result.clean and not keep:
        shutil.rmtree(work, ignore_errors=True)
    else:
        result.logs = str(work / "logs")
    return result


def line(r: Outcome, k: int, total: int) -> str:
    kinds = ",".join(f["kind"] for f in r.faults)
    if r.harness:
        verdict = f"HARNESS: {r.harness}"
    elif r.clean:
        verdict = "clean"
    else:
        verdict = "; ".join(f"{f['check']}: {f['detail']}" for f in r.failures[:3])
    name = Path(r.scenario).stem
    return (
        f"[{k:>3}/{total}] run {r.index} {name} {kinds} -> {r.state} ({r.run_s:.1f} s): {verdict}"
    )


def _pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


def table(results: list[Outcome], seed: int, wall: float, jobs: int) -> str:
    """The campaign's summary: outcomes, replans, time to recover, faults by kind, checks."""
    n = len(results)
    clean = sum(r.clean for r in results)
    harness = sum(r.harness is not None for r in results)
    states = Counter(r.state for r in results if r.harness is None)
    replans = [r.replans for r in results if r.harness is None]
    rec = [r.recover_s for r in results if r.recover_s is not None]
    lines = [
        f"fault campaign: seed {seed}, {n} runs, {jobs} job(s), {wall:.0f} s wall",
        f"clean: {clean} of {n} runs; harness errors: {harness}",
        "outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(states.items())),
        f"replans: mean {statistics.fmean(replans) if replans else 0:.2f}, "
        f"max {max(replans, default=0)}",
        f"time to recover (last fault -> goal over): median {_pct(rec, 0.5):.2f} s, "
        f"p90 {_pct(rec, 0.9):.2f} s, max {max(rec, default=float('nan')):.2f} s "
        f"({len(rec)} runs that ended)",
        "",
        f"{'fault kind':<20} {'runs':>4} {'clean':>5} {'failed':>6}  failing checks",
    ]
    for kind in KINDS:
        mine = [r for r in results if kind in {f["kind"] for f in r.faults}]
        if not mine:
            continue
        bad = [r for r in mine if not r.clean]
        checks = Counter(
            f["check"] for r in bad for f in {x["check"]: x for x in r.failures}.values()
        )
        what = ", ".join(f"{c} {k}" for c, k in sorted(checks.items(), key=lambda x: -x[1]))
        if any(r.harness for r in bad):
            what += f"{', ' if what else ''}harness {sum(r.harness is not None for r in bad)}"
        lines.append(f"{kind:<20} {len(mine):>4} {len(mine) - len(bad):>5} {len(bad):>6}  {what}")
    lines += ["", f"{'check':<16} {'runs failing':>12}  first finding"]
    for check in CHECKS:
        hits = [(r, f) for r in results for f in r.failures if f["check"] == check]
        runs = len({r.index for r, _ in hits})
        first = f"run {hits[0][0].index}: {hits[0][1]['detail']}"[:90] if hits else ""
        lines.append(f"{check:<16} {runs:>12}  {first}")
    return "\n".join(lines)


def figure(results: list[Outcome], path: Path, title: str) -> None:
    """Clean and failed runs by fault kind, outcomes, and time to recover per run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b, c) = plt.subplots(1, 3, figsize=(16, 5.5), gridspec_kw={"width_ratios": [3, 1, 2]})
    kinds = [k for k in KINDS if any(k in {f["kind"] for f in r.faults} for r in results)]
    ok = [sum(r.clean for r in results if k in {f["kind"] for f in r.faults}) for k in kinds]
    bad = [sum(not r.clean for r in results if k in {f["kind"] for f in r.faults}) for k in kinds]
    a.barh(kinds, ok, color="tab:green", label="clean")
    a.barh(kinds, bad, left=ok, color="tab:red", label="not clean")
    a.invert_yaxis()
    a.set_xlabel("runs with this fault")
    a.legend(loc="lower right")
    states = Counter("harness" if r.harness else r.state for r in results)
    b.bar(list(states), list(states.values()), color="tab:blue")
    b.set_ylabel("runs")
    b.set_title("final state")
    b.tick_params(axis="x", rotation=45)
    xs = [r.index for r in results if r.recover_s is not None]
    ys = [r.recover_s for r in results if r.recover_s is not None]
    colors = ["tab:green" if r.clean else "tab:red" for r in results if r.recover_s is not None]
    c.scatter(xs, ys, c=colors, s=14)
    c.set_xlabel("run")
    c.set_ylabel("time to recover (s)")
    c.set_title("last fault -> goal over")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="how many runs (default 200)")
    ap.add_argument("--seed", type=int, default=1, help="campaign seed: same seed, same mixes")
    ap.add_argument("--only", type=int, action="append", default=[], metavar="I",
                    help="run only run I of the seed (repeatable)")  # fmt: skip
    ap.add_argument("--jobs", type=int, default=2, help="runs at the same time (default 2)")
    ap.add_argument("--timeout", type=float, default=20.0, help="s after the goal: stuck")
    ap.add_argument("--out", type=Path, default=Path("out/faults"))
    ap.add_argument("--keep-logs", action="store_true", help="keep the logs of clean runs too")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.jobs < 1:
        ap.error("--runs and --jobs must be >= 1")

    def on_signal(signum: int, frame: FrameType | None) -> None:
        if not INTERRUPTED.is_set():  # once: a second signal must not cut the clean-up short
            INTERRUPTED.set()
            raise KeyboardInterrupt  # every run stops and stops its processes

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    scenarios = plans()
    indices = args.only or list(range(args.runs))
    mixes = [draw(i, args.seed, scenarios) for i in indices]
    cfg = Config(
        timeout=args.timeout, env={k: v for k, v in os.environ.items() if k.startswith("OOS_")}
    )
    results: list[Outcome] = []

    def done(r: Outcome) -> None:
        results.append(r)
        print(line(r, len(results), len(mixes)), flush=True)

    pool = ThreadPoolExecutor(args.jobs)
    try:
        for r in pool.map(lambda m: one(m, args.out, cfg, args.keep_logs), mixes):
            done(r)
    except KeyboardInterrupt:
        print("interrupted: stopping the runs; the table covers those that ended", file=sys.stderr)
        INTERRUPTED.set()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    results.sort(key=lambda r: r.index)
    wall = time.monotonic() - t0
    text = table(results, args.seed, wall, args.jobs)
    print()
    print(text)
    doc = {
        "schema": "oos.bench.faults/1",
        "seed": args.seed,
        "runs": len(results),
        "wall_s": round(wall, 1),
        "config": {k: v for k, v in cfg.__dict__.items() if k != "env"},
        "results": [r.__dict__ for r in results],
    }
    (args.out / "results.json").write_text(json.dumps(doc, indent=1) + "\n")
    (args.out / "table.txt").write_text(text + "\n")
    clean = sum(r.clean for r in results)
    title = f"fault campaign, seed {args.seed}: {clean} of {len(results)} runs clean"
    figure(results, args.out / "faults.png", title)
    print(f"\nresults: {args.out / 'results.json'}; figure: {args.out / 'faults.png'}")
    return 0 if results and all(r.clean for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
