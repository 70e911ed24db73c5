"""The command line of `oos link` (the relay itself is oos.sim.link): flags, the shaping
flags applied to the schedule, and the argv other tools use to start a local relay."""

from __future__ import annotations

import argparse
import signal
import threading
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from types import FrameType

from oos.cli.exit_codes import ExitCode
from oos.sim.link import Relay
from oos.sim.schedule import Schedule, load_schedule

__all__ = ["build_parser", "link_args", "link_main", "shaped"]


def _host_port(text: str, flag: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep:
        host = "127.0.0.1"
    try:
        return host or "127.0.0.1", int(port)
    except ValueError:
        raise ValueError(f"{flag}: expected [HOST:]PORT, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    """The flags of `oos link`."""
    p = argparse.ArgumentParser(prog="oos link", description="ground link simulator (TCP relay)")
    p.add_argument(
        "--listen",
        required=True,
        metavar="[HOST:]PORT",
        help="where the ground side connects (host default 127.0.0.1)",
    )
    p.add_argument(
        "--target",
        required=True,
        metavar="HOST:PORT",
        help="the onboard executive's zenoh TCP listen endpoint",
    )
    p.add_argument(
        "--schedule",
        default=None,
        metavar="FILE.yaml",
        help="contact windows or blackouts, cut or fade edges (default: always up)",
    )
    p.add_argument(
        "--latency",
        default=None,
        metavar="S[,S]",
        help="one-way latency in seconds, uplink[,downlink] (overrides the schedule's)",
    )
    p.add_argument(
        "--rate",
        default=None,
        metavar="B[,B]",
        help="bytes/s, uplink[,downlink] (overrides the schedule's; default unlimited)",
    )
    return p


def link_args(listen: int, target_port: int, schedule: Path) -> list[str]:
    """The `oos link` command line for a local relay: ground side on `listen`, the
    executive on 127.0.0.1:`target_port`, edges from `schedule`."""
    return ["link", "--listen", str(listen), "--target", f"127.0.0.1:{target_port}",
            "--schedule", str(schedule)]  # fmt: skip


def _pair(text: str, flag: str, positive: bool) -> tuple[float, float]:
    parts = text.split(",")
    try:
        values = [float(x) for x in parts]
    except ValueError:
        values = []
    ok = len(values) in (1, 2) and all(v == v and (v > 0 if positive else v >= 0) for v in values)
    if not ok:
        want = "positive numbers" if positive else "seconds >= 0"
        raise ValueError(f"{flag}: expected one or two {want} (uplink,downlink), got {text!r}")
    return values[0], values[-1]


def shaped(schedule: Schedule, latency: str | None, rate: str | None) -> Schedule:
    """`schedule` with the `--latency` and `--rate` flags applied (each "up[,down]")."""
    up, down = schedule.uplink, schedule.downlink
    if latency is not None:
        lu, ld = _pair(latency, "--latency", positive=False)
        up, down = replace(up, latency=lu), replace(down, latency=ld)
    if rate is not None:
        ru, rd = _pair(rate, "--rate", positive=True)
        up, down = replace(up, rate=ru), replace(down, rate=rd)
    return replace(schedule, uplink=up, downlink=down)


def link_main(argv: Sequence[str] | None = None) -> ExitCode:
    """`oos link`: parses `argv` and relays until SIGINT/SIGTERM (`ExitCode.OK`).

    Bad input raises (a `ScheduleError` or other ValueError, or an OSError such as a port
    that is taken), reported by `oos.cli.main` as `oos link: error: ...` with
    `ExitCode.BAD_INPUT`."""
    args = build_parser().parse_args(argv)
    schedule = load_schedule(args.schedule) if args.schedule else Schedule()
    schedule = shaped(schedule, args.latency, args.rate)
    listen, target = _host_port(args.listen, "--listen"), _host_port(args.target, "--target")
    relay = Relay(listen, target, schedule)

    def on_signal(signum: int, frame: FrameType | None) -> None:
        relay.stopping.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
    host = relay.server.getsockname()[0]
    relay.say(f"relaying {host}:{relay.port} -> {args.target}")
    relay.run()
    return ExitCode.OK
