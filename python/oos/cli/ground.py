"""`oos ground submit|status|watch|pause|resume|abort|fetch-log`: a ground station.

Each action opens its own Zenoh session to the executive (or to the link simulator in front
of it). `submit`, `pause`, `resume` and `abort` are telecommands: the exit code follows the
executive's reply (0 OK, 3 INFEASIBLE, 2 any other refusal, 1 no reply). `status` and
`fetch-log` are questions the executive answers on request; `watch` follows the telemetry
(holding the `ground` liveliness token) until the goal ends or Ctrl-C.

`--key FILE` signs every telecommand and query (docs/security.md); the signer keeps its
sequence numbers in `FILE.seq.sqlite` next to the key unless `--seq-state` says where.
Without `--key` they go out unsigned, which only an executive run `--insecure` accepts.
A refusal (UNAUTHENTICATED, REPLAYED, FORBIDDEN, ...) is printed with its code, exit 2.
"""

from __future__ import annotations

import argparse
import sys
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from oos import msgs
from oos.cli.exit_codes import CommandError, ExitCode
from oos.ground.fleet import add_fleet_arguments, selection
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args

if TYPE_CHECKING:
    from oos.security import Signer


def add_key_arguments(p: argparse.ArgumentParser) -> None:
    """`--key FILE` (sign with it) and `--seq-state FILE` (where its sequence numbers go)."""
    p.add_argument(
        "--key",
        type=Path,
        default=None,
        metavar="FILE",
        help="key file to sign telecommands and queries with (oos keys new); without it "
        "they go unsigned, which only an executive run --insecure accepts",
    )
    p.add_argument(
        "--seq-state",
        type=Path,
        default=None,
        metavar="FILE",
        help="the signer's sequence-number file (default: next to the key, FILE.seq.sqlite)",
    )


def signer_from_args(args: argparse.Namespace) -> Signer | None:
    """The `Signer` of `--key`, or None."""
    if getattr(args, "key", None) is None:
        return None
    from oos.security import Signer

    return Signer.from_key_file(args.key, args.seq_state)


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("ground", help="command and watch the executive from the ground")
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    s = sub.add_parser("submit", help="send a goal (YAML: a `goal:` list of placements)")
    s.add_argument("goal", type=Path)
    s.add_argument("--id", default=None, help="goal id (default: a fresh one)")
    add_key_arguments(s)
    add_session_arguments(s)
    s.set_defaults(run=run_submit)
    for name in ("pause", "resume", "abort"):
        c = sub.add_parser(name, help=f"{name} the running goal")
        c.add_argument("--id", default=None)
        add_key_arguments(c)
        add_session_arguments(c)
        c.set_defaults(run=run_simple, kind=name)
    fl = sub.add_parser("fetch-log", help="fetch the executive's onboard recording (MCAP)")
    fl.add_argument("--out", type=Path, required=True)
    add_key_arguments(fl)
    add_session_arguments(fl)
    fl.set_defaults(run=run_fetch_log)
    st = sub.add_parser(
        "status", help="ask the executive for its current status", conflict_handler="resolve"
    )
    st.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the answer")
    add_key_arguments(st)
    add_session_arguments(st)
    add_fleet_arguments(st)
    st.set_defaults(run=run_status)
    w = sub.add_parser("watch", help="show live status and events", conflict_handler="resolve")
    w.add_argument(
        "--until",
        choices=["done", "never"],
        default="never",
        help="stop when the goal ends (done, aborted, holding safe)",
    )
    w.add_argument("--timeout", type=float, default=0, help="give up after this many seconds")
    w.add_argument(
        "--foxglove",
        action="store_true",
        help="also serve the client in 3D to Foxglove (WebSocket)",
    )
    w.add_argument("--foxglove-port", type=int, default=8765)
    add_key_arguments(w)  # watching sends nothing; taken so every ground node has one set
    add_session_arguments(w)
    add_fleet_arguments(w)
    w.set_defaults(run=run_watch)


def _exit(ack: msgs.Ack) -> int:
    """OK: the reply on stdout, exit 0; a refusal: an error with the reply's code."""
    if ack.code == msgs.ReplyCode.OK:
        print(f"{ack.code}: {ack.message}" if ack.message else str(ack.code))
        return ExitCode.OK
    code = {
        msgs.ReplyCode.INFEASIBLE: ExitCode.NO_PLAN,
        msgs.ReplyCode.TIMEOUT: ExitCode.ERROR,
    }.get(ack.code, ExitCode.BAD_INPUT)
    raise CommandError(code, f"{ack.code}: {ack.message}" if ack.message else str(ack.code))


def _station_code(e: Exception) -> ExitCode:
    """A refused question exits as a refused telecommand does (2); no answer is 1."""
    from oos.ground.station import Refused

    auth = (msgs.ReplyCode.UNAUTHENTICATED, msgs.ReplyCode.REPLAYED, msgs.ReplyCode.FORBIDDEN)
    return ExitCode.BAD_INPUT if isinstance(e, Refused) and e.code in auth else ExitCode.ERROR


def run_submit(args: argparse.Namespace) -> int:
    from oos.ground.station import load_goal, send

    tc = load_goal(args.goal, args.id or f"goal-{uuid.uuid4().hex[:8]}")
    signer = signer_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        return _exit(send(session, namespace_from_args(args), tc, signer=signer))


def run_simple(args: argparse.Namespace) -> int:
    from oos.ground.station import send

    kinds: dict[str, type[msgs.Pause] | type[msgs.Resume] | type[msgs.Abort]] = {
        "pause": msgs.Pause,
        "resume": msgs.Resume,
        "abort": msgs.Abort,
    }
    tc: msgs.Telecommand = kinds[args.kind](
        id=args.id or f"{args.kind}-{uuid.uuid4().hex[:8]}", sender="ground"
    )
    signer = signer_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        return _exit(send(session, namespace_from_args(args), tc, signer=signer))


def run_fetch_log(args: argparse.Namespace) -> int:
    """Writes what the executive has recorded so far to --out (blackouts included)."""
    from oos.ground.station import StationError, fetch_log

    signer = signer_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        try:
            data = fetch_log(session, namespace_from_args(args), signer=signer)
        except StationError as e:
            raise CommandError(_station_code(e), str(e)) from e
    args.out.write_bytes(data)
    print(f"fetched {len(data)} bytes to {args.out}")
    return ExitCode.OK


def run_status(args: argparse.Namespace) -> int:
    """Asks the executive for its status (a query: no `ground` token, nothing buffered);
    with several `--servicer` or `--all`, every one, side by side."""
    from oos.ground.station import StationError, describe_status, query_status

    chosen = selection(args)
    if chosen is None or len(chosen) > 1:
        return _status_fleet(args, chosen)
    signer = signer_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        try:
            st = query_status(session, namespace_from_args(args), args.timeout, signer)
        except StationError as e:
            raise CommandError(_station_code(e), str(e)) from e
    print(describe_status(st))
    return ExitCode.OK


def _status_fleet(args: argparse.Namespace, chosen: list[str] | None) -> int:
    from rich.console import Console

    from oos.ground.fleet import query_fleet, routers_seen, side_by_side

    signer = signer_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        statuses = query_fleet(session, chosen, args.timeout, signer)
        routers = routers_seen(session, min(args.timeout, 2.0))
    if not statuses:
        raise CommandError(ExitCode.ERROR, "no executive is reachable")
    shown: dict[str, msgs.Status | str | None] = dict(statuses)
    extra = {"routers": [", ".join(routers.get(s, [])) or "-" for s in shown]}
    Console().print(side_by_side(shown, extra))
    if not any(isinstance(st, msgs.Status) for st in statuses.values()):
        raise CommandError(ExitCode.ERROR, "no executive answered")
    return ExitCode.OK


def _watch_fleet(args: argparse.Namespace, chosen: list[str] | None) -> int:
    from rich.console import Console

    from oos.ground.fleet import FleetStation, FleetView, follow_fleet

    view = FleetView()
    with zenoh.open(config_from_args(args)) as session:
        station = FleetStation(session, chosen)
        try:
            finished = follow_fleet(station, view, Console(), args.timeout, args.until == "done")
        finally:
            station.close()
    if not finished:
        raise CommandError(ExitCode.ERROR, f"timed out after {args.timeout:g} s")
    for s, w in sorted(view.watchers.items()):
        if w.status is not None:
            print(f"final {s}: {w.status.state} ({w.status.detail})")
    return ExitCode.OK


def run_watch(args: argparse.Namespace) -> int:
    """Events and a progress bar until the goal ends or Ctrl-C; with `--foxglove`, also a
    Foxglove WebSocket server showing the client in 3D live. With several `--servicer` or
    `--all`: a table, one column per servicer, until every goal ends."""
    from rich.console import Console

    chosen = selection(args)
    if chosen is None or len(chosen) > 1:
        if args.foxglove:
            raise ValueError("--foxglove shows one servicer: give one --servicer")
        return _watch_fleet(args, chosen)

    from oos.ground.watcher import GroundWatcher, follow
    from oos.msgs import keys

    watcher = GroundWatcher()
    on_sample = _foxglove_mirror(args.foxglove_port) if args.foxglove else None
    ns = namespace_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        # Subscribe before announcing: the executive delivers buffered telemetry when it sees
        # the token, so the subscription must reach it first.
        sub = session.declare_subscriber(keys.all_tm(ns))
        token = session.liveliness().declare_token(keys.alive(msgs.GROUND_NODE, ns))
        until_done = args.until == "done"
        finished = follow(sub, watcher, Console(), args.timeout, until_done, on_sample=on_sample)
        token.undeclare()  # type: ignore[no-untyped-call]
    if not finished:
        raise CommandError(ExitCode.ERROR, f"timed out after {args.timeout:g} s")
    st = watcher.status
    if st is not None:
        print(f"final: {st.state} ({st.detail})")
    return ExitCode.OK


def _foxglove_mirror(port: int) -> Callable[[str, bytes], None]:
    """Starts the Foxglove server on `port` (loopback) and returns what feeds it a sample.
    A port that is taken is bad input: ValueError naming the port."""
    import foxglove

    from oos.executive.recording.foxglove_scene import FoxgloveMirror

    context = foxglove.Context()
    try:
        server = foxglove.start_server(name="oos", port=port, context=context)
    except RuntimeError as e:  # foxglove reports every failure to bind as a RuntimeError
        reason = str(e).removeprefix("FoxgloveError: ")
        raise ValueError(f"--foxglove-port {port}: cannot serve Foxglove there ({reason})") from e
    mirror = FoxgloveMirror(context)
    print(f"Foxglove: open ws://127.0.0.1:{server.port}", file=sys.stderr)

    def on_sample(key: str, data: bytes) -> None:
        mirror.take(key, data, time.time_ns())

    return on_sample
