"""`oos exec`: the onboard executive node (msgs/README.md and docs/domain.md#replanning)."""

from __future__ import annotations

import argparse
import gc
import logging
from pathlib import Path

from oos.cli.exit_codes import ExitCode
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("exec", help="run the onboard executive node")
    p.add_argument("--scenario", type=Path, required=True, help="the client and servicer at start")
    p.add_argument(
        "--state-db",
        type=Path,
        default=None,
        help="SQLite file to persist goal, plan, progress and world (resume on restart)",
    )
    p.add_argument(
        "--step-timeout",
        type=float,
        default=30.0,
        help="seconds an operator may take before the arm link counts as lost",
    )
    p.add_argument("--db", type=Path, default=None, help="workspace cache file")
    p.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE.mcap",
        help="record every input and output onboard (for oos replay --verify)",
    )
    add_session_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.node.core import ExecutiveCore
    from oos.executive.node.executive_node import run_executive
    from oos.executive.scenario.loader import load_scenario

    logging.basicConfig(level=logging.INFO, format="%(asctime)s exec %(levelname)s %(message)s")
    scenario = load_scenario(args.scenario)
    kin = kinematics_for(scenario, args.db)
    core = ExecutiveCore(scenario.state, kin, scenario.name, args.step_timeout)
    ns = namespace_from_args(args)
    recorder = None
    if args.record is not None:
        from oos.executive.recording.onboard import OnboardLog, scenario_metadata

        restored = args.state_db is not None and args.state_db.exists()
        meta = scenario_metadata(args.scenario, scenario.name, kin.arm_file, args.servicer)
        meta |= {"step_timeout": str(args.step_timeout), "restored": "yes" if restored else "no"}
        recorder = OnboardLog(args.record, ns, meta)
    # Everything made so far (the imported modules, the arm and its workspace model, the
    # scenario) lives as long as the process, so the cyclic collector need not scan it
    # again. In a loop of plans, the passes over the oldest generation that now and then
    # follow a plan took up to 9 ms with it scanned and up to 4 ms without (the plan itself,
    # the paper's reversed k = 9 stack: about 6 ms): jitter a replan can do without.
    gc.freeze()
    try:
        run_executive(
            config_from_args(args), ns, core, args.state_db, args.lease_ms / 1000, recorder
        )
    finally:
        if recorder is not None:
            recorder.close()
    return ExitCode.OK
