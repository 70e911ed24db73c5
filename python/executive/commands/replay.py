"""`oos replay --verify FILE` and `oos replay --summary FILE`: what a recording says (issue 6)."""

from __future__ import annotations

import argparse
from pathlib import Path

from executive.exit_codes import ExitCode


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("replay", help="verify or summarise a recording (MCAP)")
    p.add_argument("file", type=Path)
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--verify",
        action="store_true",
        help="re-run the executive on the recorded inputs; same decisions?",
    )
    mode.add_argument("--summary", action="store_true", help="print a timeline, write a PNG")
    p.add_argument("--out", type=Path, default=None, help="timeline PNG (default FILE.png)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if not args.file.exists():
        raise ValueError(f"{args.file}: no such file")
    if args.verify:
        from executive.recording.verify import core_for, verify

        report = verify(args.file, core_for(args.file))
        print(
            f"{args.file}: {report.inputs} inputs, {report.outputs} outputs "
            f"({report.plans} plans, {report.commands} commands)"
        )
        if report.ok:
            print("verified: the executive makes the same decisions on the recorded inputs")
            return ExitCode.OK
        d = report.divergence
        assert d is not None
        print(f"DIVERGES at output {d.index}, after input {d.after_input}")
        print(f"  recorded: {d.recorded[:400]}")
        print(f"  replayed: {d.replayed[:400]}")
        return ExitCode.ERROR
    from executive.recording.summary import summarise

    out = args.out or args.file.with_suffix(".png")
    for line in summarise(args.file, out):
        print(line)
    print(f"wrote {out}")
    return ExitCode.OK
