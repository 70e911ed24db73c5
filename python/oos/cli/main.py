"""`oos`: the command line. Parses arguments, dispatches, and maps errors to exit codes.

Each subcommand lives in its own module with `add_parser(subparsers)` and a `run(args) -> int`;
this file only wires them and is the one place that turns exceptions into exit codes.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from oos.cli.exit_codes import ExitCode


def build_parser() -> argparse.ArgumentParser:
    from oos.cli import demo, ground, nodes, onboard, planning, replay, workspace

    commands = [demo, planning, onboard, nodes, ground, replay, workspace]

    parser = argparse.ArgumentParser(prog="oos", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in commands:
        command.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `oos` console script."""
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
    except (ValueError, OSError) as e:
        # Every input error of oos is a ValueError subclass whose text names file and field.
        print(f"oos {args.command}: error: {e}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    return code


if __name__ == "__main__":
    sys.exit(main())
