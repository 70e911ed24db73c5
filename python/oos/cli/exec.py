"""`oos exec`: the onboard executive node (msgs/README.md and docs/domain.md#replanning).

Telecommands and queries must be signed with a key of `--keys` (docs/security.md); the
executive refuses to start without `--keys` unless told `--insecure` (lab only: unsigned
telecommands accepted, and every status says so). Everything it sends the arm is signed
with the onboard key of `--arm-key`, needed unless `--insecure` as well.
"""

from __future__ import annotations

import argparse
import gc
import logging
from pathlib import Path
from typing import TYPE_CHECKING

from oos.cli.auth_args import auth_arguments
from oos.cli.exit_codes import CommandError, ExitCode
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args

if TYPE_CHECKING:
    from oos.executive.node.arm_link import ArmLink
    from oos.executive.node.tc_auth import TcGate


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
    auth = auth_arguments(
        p, "key files (or directories of *.key.json) telecommands must be signed with; repeatable"
    )
    auth.add_argument(
        "--windows",
        type=Path,
        default=None,
        metavar="FILE",
        help="SQLite file of the anti-replay windows (default: next to --state-db as "
        "<name>.tc-windows.sqlite; without one, ~/.local/state/oos/<servicer>/)",
    )
    auth.add_argument(
        "--arm-key",
        type=Path,
        default=None,
        metavar="FILE",
        help="the onboard key every arm command, stop and state request is signed with "
        "(its counter: next to --state-db as <name>.arm-seq.sqlite, else next to the key)",
    )
    auth.add_argument(
        "--insecure",
        action="store_true",
        help="LAB ONLY: also accept unsigned (oos.tc/1) telecommands, every status saying "
        "so; without --arm-key, send the arm unsigned requests",
    )
    add_session_arguments(p, "executive")
    p.set_defaults(run=run)


def gate_from_args(args: argparse.Namespace, ns: str) -> TcGate:
    """The telecommand gate of `--keys` / `--insecure`; neither is an error (exit 2)."""
    from oos.executive.node.tc_auth import TcGate, default_windows_path

    if not args.keys and not args.insecure:
        raise CommandError(
            ExitCode.BAD_INPUT,
            "no --keys: the executive accepts only signed telecommands; give --keys DIR "
            "(oos keys new, or the ground/ folder of oos demo's keys) or, in a lab only, "
            "--insecure",
        )
    if not args.keys:
        return TcGate(ns, None, insecure=True)
    windows = args.windows or default_windows_path(args.state_db, args.servicer)
    return TcGate.from_keys(args.keys, windows, ns, insecure=args.insecure)


def arm_link_from_args(args: argparse.Namespace, ns: str) -> ArmLink:
    """The arm link's signer of `--arm-key`; without one only `--insecure` may go on."""
    from oos.executive.node.arm_link import ArmLink

    if args.arm_key is None:
        if not args.insecure:
            raise CommandError(
                ExitCode.BAD_INPUT,
                "no --arm-key: the arm acts only on requests signed with an onboard key; "
                "give --arm-key FILE (oos keys new --role onboard, or onboard/arm.key.json "
                "of oos demo's keys) or, in a lab only, --insecure",
            )
        return ArmLink(None, ns)
    return ArmLink.from_key_file(args.arm_key, args.state_db, ns)


def run(args: argparse.Namespace) -> int:
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.node.core import ExecutiveCore
    from oos.executive.node.executive_node import run_executive
    from oos.executive.scenario.loader import load_scenario

    logging.basicConfig(level=logging.INFO, format="%(asctime)s exec %(levelname)s %(message)s")
    ns = namespace_from_args(args)
    gate = gate_from_args(args, ns)  # before the slow part: a missing key fails at once
    log = logging.getLogger("oos.exec")
    (log.warning if args.insecure else log.info)("%s", gate.describe())
    if gate.sadb is not None and args.state_db is None and args.windows is None:
        log.info("no --state-db: telecommand windows kept in %s", gate.sadb.state_path)
    arm_link = arm_link_from_args(args, ns)
    (log.info if arm_link.signer is not None else log.warning)("%s", arm_link.describe())
    scenario = load_scenario(args.scenario)
    kin = kinematics_for(scenario, args.db)
    core = ExecutiveCore(
        scenario.state, kin, scenario.name, args.step_timeout, insecure=args.insecure
    )
    recorder = None
    if args.record is not None:
        from oos.executive.recording.onboard import OnboardLog, scenario_metadata

        restored = args.state_db is not None and args.state_db.exists()
        meta = scenario_metadata(args.scenario, scenario.name, kin.arm_file, args.servicer)
        meta |= {"step_timeout": str(args.step_timeout), "restored": "yes" if restored else "no",
                 "insecure": "yes" if args.insecure else "no"}  # fmt: skip
        recorder = OnboardLog(args.record, ns, meta)
    # Everything made so far (the imported modules, the arm and its workspace model, the
    # scenario) lives as long as the process, so the cyclic collector need not scan it
    # again. In a loop of plans, the passes over the oldest generation that now and then
    # follow a plan took up to 9 ms with it scanned and up to 4 ms without (the plan itself,
    # the paper's reversed k = 9 stack: about 6 ms): jitter a replan can do without.
    gc.freeze()
    try:
        run_executive(
            config_from_args(args), ns, core, args.state_db, args.lease_ms / 1000, recorder, gate,
            arm_link,
        )  # fmt: skip
    finally:
        arm_link.close()
        gate.close()
        if recorder is not None:
            recorder.close()
    return ExitCode.OK
