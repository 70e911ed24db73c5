"""`oos replay FILE [--verify | --summary]`: play back, verify or summarise a recording.

Without a mode the recorded messages are published again under their keys (at `--rate`);
`--verify` re-runs the executive offline on the recorded inputs and compares its outputs
(exit 1 at the first difference; a cut recording is verified up to where it ends, exit 0);
`--summary` prints a timeline and draws it to a PNG.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from oos.cli.exit_codes import CommandError, ExitCode
from oos.msgs.session import add_session_arguments, config_from_args


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("replay", help="play back, verify or summarise a recording (MCAP)")
    p.add_argument("file", type=Path)
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--verify",
        action="store_true",
        help="re-run the executive on the recorded inputs; same decisions?",
    )
    mode.add_argument("--summary", action="store_true", help="print a timeline, write a PNG")
    p.add_argument("--out", type=Path, default=None, help="timeline PNG (default FILE.png)")
    p.add_argument(
        "--keys",
        type=Path,
        action="append",
        default=[],
        metavar="DIR",
        help="with --verify: the executive's key files, to re-check every recorded MAC "
        "(without, the windows and roles are re-derived and the MAC outcomes taken as recorded)",
    )
    play = p.add_argument_group("playback (no --verify/--summary)")
    play.add_argument("--rate", type=float, default=1.0, help="time scale (2 = twice as fast)")
    play.add_argument("--start", type=float, default=0.0, help="seconds from the first message")
    play.add_argument("--end", type=float, default=None, help="seconds from the first message")
    play.add_argument("--topics", nargs="*", default=[], help="keep topics containing these words")
    play.add_argument("--loop", action="store_true")
    add_session_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from oos.executive.recording.mcap_log import check_mcap

    check_mcap(args.file)  # a missing file, a directory, another format: exit 2, one line
    if not args.verify and not args.summary:
        import zenoh

        from oos.executive.recording.playback import play

        if args.rate <= 0:
            raise ValueError(f"--rate: expected a positive factor, got {args.rate}")
        with zenoh.open(config_from_args(args)) as session:
            sent, note = play(
                session, args.file, args.rate, args.start, args.end, args.topics, args.loop
            )
        print(f"played {sent} messages from {args.file}" + (f" ({note})" if note else ""))
        return ExitCode.OK
    if args.verify:
        from oos.executive.recording.verify import core_for, verify
        from oos.ground.fleet_recording import is_fleet_recording, verify_fleet

        if is_fleet_recording(args.file):  # every executive of a fleet recording
            if not verify_fleet(args.file):
                raise CommandError(ExitCode.ERROR, f"{args.file}: not every executive verified")
            return ExitCode.OK

        report = verify(args.file, core_for(args.file), args.keys)
        print(
            f"{args.file}: {report.inputs} inputs, {report.outputs} outputs "
            f"({report.plans} plans, {report.commands} commands, {report.verdicts} verdicts)"
        )
        if report.auth:
            print(f"  {report.auth}")
        if report.ok and report.cut:
            print(
                f"verified {report.outputs} decisions up to t={report.span:.3f} s; "
                "the recording ends there (cut)"
            )
            print(f"  {report.cut}")
            return ExitCode.OK
        if report.ok:
            print("verified: the executive makes the same decisions on the recorded inputs")
            return ExitCode.OK
        d = report.divergence
        assert d is not None
        print(f"  recorded: {d.recorded[:400]}")
        print(f"  replayed: {d.replayed[:400]}")
        raise CommandError(
            ExitCode.ERROR,
            f"{args.file}: the executive decides differently at output {d.index}, "
            f"after input {d.after_input} (recorded and replayed outputs above)",
        )
    from oos.executive.recording.summary import summarise

    out = args.out or args.file.with_suffix(".png")
    for line in summarise(args.file, out):
        print(line)
    print(f"wrote {out}")
    return ExitCode.OK
