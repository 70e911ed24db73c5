"""oos rebuilds a modular satellite with a servicer's robotic arm, autonomously. A client
made of cubic modules on a grid is changed into a goal layout by Pick, Place, Lock and Unlock
steps that an HTN planner finds and checks against the arm's kinematics. The executive runs
that plan onboard over Eclipse Zenoh, replans when an operator fails and keeps working
through ground blackouts; a simulated arm and link stand in for the hardware, and a ground
station commands and watches it. Start with `oos demo`, or `oos scenario stack --blocks 10
--move 9 --reverse > s.yaml && oos plan s.yaml`.
"""

# Each command lives in its own module of oos.cli, named as the command, with
# `add_parser(subparsers)` and `run(args) -> int`; this file wires them and is the one
# place that turns exceptions into exit codes and error text.

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

import oos
from oos.cli.exit_codes import CommandError, ExitCode

COMMANDS = (
    "plan",
    "scenario",
    "exec",
    "sim",
    "link",
    "router",
    "ground",
    "record",
    "replay",
    "workspace",
    "keys",
    "demo",
    "deploy",
)
"""The commands, in the order `oos --help` lists them; each is the module oos.cli.<name>."""

EPILOG = (
    "Run `oos COMMAND --help` for a command's options. Exit codes: 0 success, 1 error, "
    "2 bad input, 3 no plan, 130 interrupted; errors go to standard error as "
    "`oos COMMAND: error: MESSAGE`."
)


def build_parser() -> argparse.ArgumentParser:
    """The `oos` parser with every command's subparser."""
    parser = argparse.ArgumentParser(prog="oos", description=__doc__, epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"oos {oos.__version__}")
    subparsers = parser.add_subparsers(
        title="commands", dest="command", required=True, metavar="COMMAND"
    )
    for name in COMMANDS:
        importlib.import_module(f"oos.cli.{name}").add_parser(subparsers)
    return parser


def error_line(command: str, message: str) -> str:
    """The one format of an error of `oos`."""
    return f"oos {command}: error: {message}"


def _report(command: str, message: str, detail: Sequence[str] = ()) -> None:
    print(error_line(command, message), file=sys.stderr)
    for line in detail:
        print(line, file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `oos` console script: runs one command, returns its exit code."""
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if getattr(args, "passthrough", False):
        args.rest = rest  # `oos sim` and `oos link` parse their own flags
    elif rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")
    try:
        code: int = args.run(args)
    except KeyboardInterrupt:
        return ExitCode.CTRL_C
    except CommandError as e:
        _report(args.command, e.message, e.detail)
        return e.code
    except (ValueError, OSError) as e:
        # Every input error of oos is a ValueError subclass whose text names file and field.
        _report(args.command, str(e))
        return ExitCode.BAD_INPUT
    return code


if __name__ == "__main__":
    sys.exit(main())
