"""`oos sim`: the simulated worker arm node (oos.sim.arm_node parses its own flags)."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "sim", help="run the simulated arm node (ground truth, fault injection)", add_help=False
    )
    p.set_defaults(run=run, passthrough=True)


def run(args: argparse.Namespace) -> int:
    from oos.sim.arm_node import sim_main

    return sim_main(args.rest)
