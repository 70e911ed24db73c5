"""`oos link`: the ground link simulator (oos.sim.link_cli parses its own flags)."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "link", help="run the ground link simulator (contact windows)", add_help=False
    )
    p.set_defaults(run=run, passthrough=True)


def run(args: argparse.Namespace) -> int:
    from oos.sim.link_cli import link_main

    return link_main(args.rest)
