"""`oos router --name NAME --listen ENDPOINT [--connect ENDPOINT] [--servicer ID] [--tls DIR]`:
a Zenoh router (oos.deploy.router). Exit 0 after SIGINT/SIGTERM, 2 on bad input."""

from __future__ import annotations

import argparse
from pathlib import Path

from oos.cli.exit_codes import ExitCode
from oos.msgs.session import DEFAULT_LEASE_MS


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("router", help="run a Zenoh router (nodes connect as clients)")
    p.add_argument("--name", default="router", help="router name (its liveliness token)")
    p.add_argument(
        "--listen", action="append", default=[], metavar="ENDPOINT", help="e.g. tcp/0.0.0.0:7447"
    )
    p.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="another router (or oos link in front of one); repeatable",
    )
    p.add_argument(
        "--servicer",
        action="append",
        default=[],
        metavar="ID",
        help="a servicer this router serves: its token oos/<ID>/alive/router-<NAME> "
        "(repeatable; default servicer1)",
    )
    p.add_argument("--lease-ms", type=int, default=DEFAULT_LEASE_MS, help="transport lease")
    p.add_argument("--zenoh-config", default=None, metavar="FILE", help="zenoh JSON5 to start from")
    p.add_argument(
        "--tls",
        type=Path,
        default=None,
        metavar="DIR",
        help="mutual TLS with the certificates of `oos keys certs` in DIR (<NAME>.pem/.key)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import logging

    from oos.deploy.router import router_config, run_router
    from oos.msgs import keys

    logging.basicConfig(level=logging.INFO, format="%(asctime)s router %(levelname)s %(message)s")
    servicers = args.servicer or ["servicer1"]
    for s in servicers:
        keys.namespace(s)  # a bad id is bad input before anything opens
    if not args.listen and not args.connect:
        raise ValueError("--listen or --connect: a router needs at least one endpoint")
    tls = (args.tls, args.name) if args.tls is not None else None
    conf = router_config(args.listen, args.connect, args.lease_ms, args.zenoh_config, tls)
    run_router(conf, args.name, servicers)
    return ExitCode.OK
