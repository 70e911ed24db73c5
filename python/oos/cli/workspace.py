"""`oos workspace build|show|check`: the arm's workspace description (paper section 5)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from oos import kin_core
from oos.cli.exit_codes import ExitCode
from oos.cli.progress import progress_bar
from oos.data import DEFAULT_ARM, packaged_arm
from oos.kin_core import workspace
from oos.kin_core.workspace_check import check_agreement


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("workspace", help="build, draw or check the workspace model")
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument(
            "--arm", type=Path, default=packaged_arm(DEFAULT_ARM), help="arm file (default: LWR 4+)"
        )
        q.add_argument("--edge", type=float, default=0.40, help="cell edge in metres")
        q.add_argument("--db", type=Path, default=None, help="cache file (default: %(default)s)")
        q.add_argument("--force", action="store_true", help="rebuild even when cached")

    b = sub.add_parser("build", help="build the model (or find it in the cache)")
    common(b)
    b.set_defaults(run=run_build)

    s = sub.add_parser("show", help="draw the forward and the inverse model to a PNG")
    common(s)
    s.add_argument("--out", type=Path, default=Path("reach.png"))
    s.add_argument("--offset", type=int, default=0, help="servicer offset index 0..7")
    s.add_argument("--orientation", type=int, default=0, help="servicer orientation 0..7")
    s.add_argument(
        "--face", default="-y", choices=workspace.FACES, help="face for the inverse view"
    )
    s.set_defaults(run=run_show)

    c = sub.add_parser("check", help="compare the model with direct IK + collision checks")
    common(c)
    c.add_argument("--samples", type=int, default=20_000)
    c.add_argument("--seed", type=int, default=2026)
    c.add_argument("--restarts", type=int, default=100, help="IK restarts of the direct check")
    c.add_argument("--json", action="store_true", help="print a JSON line last")
    c.set_defaults(run=run_check)


def _model(args: argparse.Namespace) -> tuple[kin_core.ArmFile, kin_core.WorkspaceModel]:
    if args.edge <= 0:
        raise ValueError(f"--edge: expected a positive length in metres, got {args.edge}")
    arm = kin_core.load_arm(args.arm)
    db = args.db or workspace.default_db_path()
    with progress_bar("building workspace model", sys.stderr.isatty()) as update:
        model, info = workspace.load_or_build(
            arm, db, workspace.BuildSettings(edge=args.edge), args.force, update
        )
    if info.built:
        print(
            f"built {arm.model.name} workspace ({info.reason}): {info.targets} targets, "
            f"{info.ik_calls} IK calls, {info.reachable} reachable, {info.seconds:.2f} s -> {db}",
            file=sys.stderr,
        )
    return arm, model


def run_build(args: argparse.Namespace) -> int:
    arm, model = _model(args)
    print(f"workspace model {arm.model.name}, edge {model.edge} m, radius {model.radius} cells")
    print(f"reachable (kind, cell, face) entries over 64 pose kinds: {model.reachable_entries}")
    return ExitCode.OK


def run_show(args: argparse.Namespace) -> int:
    from oos.figures.workspace import draw_workspace

    _, model = _model(args)
    face = workspace.FACES.index(args.face)
    draw_workspace(model, args.offset, args.orientation, face, args.out)
    print(f"wrote {args.out}")
    return ExitCode.OK


def run_check(args: argparse.Namespace) -> int:
    arm, model = _model(args)
    with progress_bar("checking against direct IK", sys.stderr.isatty()) as update:
        report = check_agreement(
            model, arm.model, args.samples, args.seed, args.restarts, 3, update
        )
    print(f"samples within reach: {report.samples} ({report.reachable} reachable by direct IK)")
    print(f"agreement:      {100 * report.agreement:.3f} %")
    print(f"false positive: {100 * report.false_positive:.3f} %")
    print(f"false negative: {100 * report.false_negative:.3f} %")
    print(f"direct checks took {report.seconds:.1f} s")
    if args.json:
        print(json.dumps(report.__dict__))
    return ExitCode.OK
