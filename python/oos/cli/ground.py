"""`oos ground submit|status|watch|pause|resume|abort`: a ground station over Zenoh."""

from __future__ import annotations

import argparse
import sys
import time
import uuid
from pathlib import Path

import zenoh

from oos import msgs
from oos.cli.exit_codes import ExitCode
from oos.executive.domain.steps import op_name
from oos.executive.scenario.loader import read_yaml
from oos.msgs import keys
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args

REPLY_TIMEOUT_S = 10.0


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("ground", help="command and watch the executive from the ground")
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    s = sub.add_parser("submit", help="send a goal (YAML: a `goal:` list of placements)")
    s.add_argument("goal", type=Path)
    s.add_argument("--id", default=None, help="goal id (default: a fresh one)")
    add_session_arguments(s)
    s.set_defaults(run=run_submit)
    for name in ("pause", "resume", "abort"):
        c = sub.add_parser(name, help=f"{name} the running goal")
        c.add_argument("--id", default=None)
        add_session_arguments(c)
        c.set_defaults(run=run_simple, kind=name)
    fl = sub.add_parser("fetch-log", help="fetch the executive's onboard recording (MCAP)")
    fl.add_argument("--out", type=Path, required=True)
    add_session_arguments(fl)
    fl.set_defaults(run=run_fetch_log)
    st = sub.add_parser("status", help="print the executive's next status")
    st.add_argument("--timeout", type=float, default=5.0)
    add_session_arguments(st)
    st.set_defaults(run=run_status)
    w = sub.add_parser("watch", help="show live status and events")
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
    add_session_arguments(w)
    w.set_defaults(run=run_watch)


def load_goal(path: Path, goal_id: str) -> msgs.Goal:
    """A Goal telecommand from a YAML file (`goal:` list, as in a scenario); names the entry."""
    raw = read_yaml(path, ValueError)
    items = raw.get("goal") if isinstance(raw, dict) else raw
    if not isinstance(items, list) or not items:
        raise ValueError(f"{path}: goal: expected a non-empty list of placements")
    placements = []
    for i, g in enumerate(items):
        try:
            placements.append(
                msgs.Placement(
                    module=g["module"],
                    cell=tuple(g["cell"]),
                    orientation=tuple(g.get("orientation", (0, 0, 0))),
                )
            )
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{path}: goal[{i}]: {e}") from e
    return msgs.Goal(id=goal_id, sender="ground", placements=tuple(placements))


def send(session: zenoh.Session, ns: str, tc: msgs.Telecommand) -> msgs.Ack:
    """Sends a telecommand and returns the executive's coded reply (TIMEOUT if none)."""
    for reply in session.get(
        keys.tc(ns),
        payload=msgs.encode(tc),
        timeout=REPLY_TIMEOUT_S,
        congestion_control=zenoh.CongestionControl.BLOCK,
    ):
        if reply.ok is not None:
            return msgs.decode(reply.ok.payload.to_bytes(), msgs.Ack)
    return msgs.Ack(id=tc.id, code=msgs.ReplyCode.TIMEOUT, message="no reply from the executive")


def _exit(ack: msgs.Ack) -> int:
    print(f"{ack.code}: {ack.message}" if ack.message else str(ack.code))
    if ack.code == msgs.ReplyCode.OK:
        return ExitCode.OK
    return ExitCode.NO_PLAN if ack.code == msgs.ReplyCode.INFEASIBLE else ExitCode.BAD_INPUT


def run_submit(args: argparse.Namespace) -> int:
    tc = load_goal(args.goal, args.id or f"goal-{uuid.uuid4().hex[:8]}")
    with zenoh.open(config_from_args(args)) as session:
        return _exit(send(session, namespace_from_args(args), tc))


def run_simple(args: argparse.Namespace) -> int:
    kinds: dict[str, type[msgs.Pause] | type[msgs.Resume] | type[msgs.Abort]] = {
        "pause": msgs.Pause,
        "resume": msgs.Resume,
        "abort": msgs.Abort,
    }
    tc: msgs.Telecommand = kinds[args.kind](
        id=args.id or f"{args.kind}-{uuid.uuid4().hex[:8]}", sender="ground"
    )
    with zenoh.open(config_from_args(args)) as session:
        return _exit(send(session, namespace_from_args(args), tc))


def run_fetch_log(args: argparse.Namespace) -> int:
    """Writes what the executive has recorded so far to --out (blackouts included)."""
    with zenoh.open(config_from_args(args)) as session:
        for reply in session.get(keys.exec_log(namespace_from_args(args)), timeout=REPLY_TIMEOUT_S):
            if reply.ok is not None:
                data = reply.ok.payload.to_bytes()
                args.out.write_bytes(data)
                print(f"fetched {len(data)} bytes to {args.out}")
                return ExitCode.OK
            if reply.err is not None:
                print(msgs.decode(reply.err.payload.to_bytes(), msgs.Ack).message, file=sys.stderr)
                return ExitCode.ERROR
    print("no reply from the executive", file=sys.stderr)
    return ExitCode.ERROR


def run_status(args: argparse.Namespace) -> int:
    ns = namespace_from_args(args)
    with zenoh.open(config_from_args(args)) as session:
        sub = session.declare_subscriber(keys.tm_status(ns))
        deadline = time.monotonic() + args.timeout
        while time.monotonic() < deadline:
            sample = sub.try_recv()
            if sample is None:
                time.sleep(0.05)
                continue
            st = msgs.decode(sample.payload.to_bytes(), msgs.Status)
            print(describe_status(st))
            return ExitCode.OK
    print("no status from the executive", file=sys.stderr)
    return ExitCode.ERROR


def describe_status(st: msgs.Status) -> str:
    """One line a person reads: state, goal, step, replans, links, detail."""
    links = " ".join(f"{k}:{v}" for k, v in sorted(st.links.items()))
    step = ""
    if st.current_step is not None:
        step = f" next {op_name(st.current_step)}"
    return (
        f"[{st.state}] goal {st.goal_id or '-'} step {st.step_index}/{st.step_total}{step} "
        f"replans {st.replans} links {links}" + (f" ({st.detail})" if st.detail else "")
    )


def run_watch(args: argparse.Namespace) -> int:
    from oos.cli.watch import watch

    port = args.foxglove_port if args.foxglove else None
    return watch(
        config_from_args(args), namespace_from_args(args), args.until == "done", args.timeout, port
    )
