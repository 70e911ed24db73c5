"""`oos scenario stack --blocks N --move K [--reverse] [--out FILE]`: write a scenario.

The stack is the paper's evaluation scenario (Fig. 6): K of N modules in a row are moved to
the other end. Without `--out` the YAML goes to standard output; `--out FILE` writes the
file, and `--out DIR/` writes `DIR/<name>.yaml` (the path written is printed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TextIO

from oos.cli.exit_codes import ExitCode


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    s = subparsers.add_parser("scenario", help="write evaluation scenarios (YAML)")
    sub = s.add_subparsers(dest="action", required=True, metavar="ACTION")
    st = sub.add_parser(
        "stack", help="the paper's Fig. 6 stack: move K of N modules to the other end"
    )
    st.add_argument("--blocks", type=int, required=True, metavar="N", help="modules in the row")
    st.add_argument("--move", type=int, required=True, metavar="K", help="modules to move")
    st.add_argument("--reverse", action="store_true", help="place them in inverted order")
    st.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE",
        help="write here (a directory: DIR/<name>.yaml) instead of to standard output",
    )
    st.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    return stack_command(args.blocks, args.move, args.reverse, args.out)


def stack_command(
    blocks: int, move: int, reverse: bool, out: Path | None, stdout: TextIO | None = None
) -> int:
    """Writes the stack scenario to `out` (a file or a directory), or to `stdout` when `out`
    is None. Impossible counts raise ValueError."""
    from oos.executive.scenario.writer import scenario_yaml, stack_scenario, write_scenario

    stdout = stdout or sys.stdout
    doc = stack_scenario(blocks, move, reverse)
    if out is None:
        stdout.write(scenario_yaml(doc))
        return ExitCode.OK
    target = out
    if out.is_dir() or str(out).endswith(("/", "\\")):
        target = out / f"{doc['name']}.yaml"
    print(write_scenario(doc, target), file=stdout)
    return ExitCode.OK
