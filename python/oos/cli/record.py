"""`oos record --out FILE.mcap`: a ground recorder of everything under the namespace.

Holds the `ground` liveliness token unless `--no-ground-token` (so the executive sends its
telemetry, as to any ground station) and writes every sample, liveliness included, to MCAP
until Ctrl-C. With several `--servicer` or `--all` it records the fleet in one file, each
servicer on its own key expressions (`oos/<id>/...`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from oos.cli.exit_codes import ExitCode
from oos.cli.ground import add_key_arguments, signer_from_args
from oos.ground.fleet import add_fleet_arguments, selection
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    r = subparsers.add_parser(
        "record",
        help="record the namespace to MCAP (a ground recorder)",
        conflict_handler="resolve",
    )
    r.add_argument("--out", type=Path, required=True)
    r.add_argument(
        "--scenario",
        type=Path,
        default=None,
        help="the scenario being run: its name and arm model hash go in the metadata",
    )
    r.add_argument(
        "--no-ground-token",
        action="store_true",
        help="do not count as a ground station (the executive then buffers)",
    )
    add_key_arguments(r)  # a fleet recording fetches each onboard recording at the end
    add_session_arguments(r)
    add_fleet_arguments(r)
    r.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from oos.executive.recording.recorder import record, record_fleet
    from oos.msgs import keys

    chosen = selection(args)
    if chosen is None or len(chosen) > 1:
        if args.scenario is not None:
            raise ValueError("--scenario names one servicer's run: give one --servicer")
        namespaces = None if chosen is None else [keys.namespace(s) for s in chosen]
        meta = {"servicer_id": "all" if chosen is None else ",".join(chosen)}
        n = record_fleet(
            config_from_args(args), namespaces, args.out, meta, not args.no_ground_token,
            signer=signer_from_args(args),
        )  # fmt: skip
        print(f"recorded {n} messages to {args.out}")
        return ExitCode.OK
    meta = {"servicer_id": args.servicer}
    if args.scenario is not None:
        from oos import kin_core
        from oos.executive.recording.onboard import scenario_metadata
        from oos.executive.scenario.loader import load_scenario

        sc = load_scenario(args.scenario)
        arm = kin_core.load_arm(sc.arm)
        meta = scenario_metadata(args.scenario, sc.name, arm, args.servicer)
    n = record(
        config_from_args(args), namespace_from_args(args), args.out, meta, not args.no_ground_token
    )
    print(f"recorded {n} messages to {args.out}")
    return ExitCode.OK
