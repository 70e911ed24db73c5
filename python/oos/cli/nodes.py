"""`oos sim` and `oos link`: the simulated arm node and the link simulator (oos.sim)."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    sim = subparsers.add_parser("sim", help="run the simulated arm node", add_help=False)
    sim.set_defaults(run=run_sim, passthrough=True)
    link = subparsers.add_parser(
        "link", help="run the link simulator (contact windows)", add_help=False
    )
    link.set_defaults(run=run_link, passthrough=True)


def run_sim(args: argparse.Namespace) -> int:
    from oos.sim.arm_node import sim_main

    return int(sim_main(args.rest) or 0)


def run_link(args: argparse.Namespace) -> int:
    from oos.sim.link import link_main

    return int(link_main(args.rest) or 0)
