"""`oos link`: the ground link simulator, a TCP relay that is cut outside contact windows.

    oos link --listen 7448 --target 127.0.0.1:7447 --schedule passes.yaml

The ground station connects its Zenoh session to `--listen PORT`; every accepted connection
is relayed byte for byte to `--target` (the executive's Zenoh listen endpoint). Outside a
contact window every relayed connection is closed and new ones are refused (accepted and
reset at once), so both Zenoh peers see a real disconnect: their transports die, liveliness
tokens vanish, and the ground's session reconnects by itself when the next window opens.
This only works because oos sessions disable scouting and gossip (msgs.session): the ground
cannot find a way around the relay.

Schedule (YAML, seconds from the relay's start), either form:

    windows: [{start: 0, end: 5}, {start: 12, end: 1e9}]   # link up inside these
    blackouts: [{start: 5, duration: 7}]                    # link up except inside these

No schedule = always up. Window changes are printed on stdout (`link: up at 12.00 s`).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import socket
import struct
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from oos.cli.exit_codes import ExitCode
from oos.executive.scenario.loader import read_yaml

POLL = 0.02
"""Seconds between schedule checks: how late a window edge can cut or restore the link."""


class ScheduleError(ValueError):
    """A schedule file that cannot be used; the message names the entry."""


@dataclass(frozen=True)
class Schedule:
    """Contact windows as [start, end) intervals in seconds from the start, sorted."""

    windows: tuple[tuple[float, float], ...] = ((0.0, float("inf")),)

    def up(self, t: float) -> bool:
        """Whether the link is up `t` s after the start."""
        return any(s <= t < e for s, e in self.windows)


def _num(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or v != v:
        raise ScheduleError(f"{where}: expected seconds, got {v!r}")
    return float(v)


def parse_schedule(doc: Any, where: str = "schedule") -> Schedule:
    """A schedule from a parsed YAML document (see the module doc); None = always up."""
    if doc is None:
        return Schedule()
    if (
        not isinstance(doc, dict)
        or len(doc) != 1
        or next(iter(doc)) not in ("windows", "blackouts")
    ):
        raise ScheduleError(f"{where}: expected a mapping with one key, windows or blackouts")
    kind, entries = next(iter(doc.items()))
    if not isinstance(entries, list):
        raise ScheduleError(f"{where}: {kind}: expected a list")
    spans = []
    for i, e in enumerate(entries):
        w = f"{where}: {kind}[{i}]"
        if not isinstance(e, dict) or "start" not in e:
            raise ScheduleError(f"{w}: expected {{start: S, end: E}} or {{start: S, duration: D}}")
        start = _num(e["start"], f"{w}: start")
        end = start + _num(e["duration"], f"{w}: duration") if "duration" in e else None
        if "end" in e:
            end = _num(e["end"], f"{w}: end")
        if end is None or end < start:
            raise ScheduleError(f"{w}: needs an end (or duration) not before its start")
        spans.append((start, end))
    spans.sort()
    if kind == "windows":
        return Schedule(tuple(spans))
    up: list[tuple[float, float]] = []
    t = 0.0
    for s, e in spans:
        if s > t:
            up.append((t, s))
        t = max(t, e)
    up.append((t, float("inf")))
    return Schedule(tuple(up))


def load_schedule(path: str | Path) -> Schedule:
    """Read a schedule YAML file."""
    return parse_schedule(read_yaml(path, ScheduleError), str(path))


def _reset(sock: socket.socket) -> None:
    """Close with RST (linger 0), so the peer learns at once that the link is gone."""
    with contextlib.suppress(OSError):
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    with contextlib.suppress(OSError):
        sock.shutdown(socket.SHUT_RDWR)
    sock.close()


class Relay:
    """Accepts on `listen`, relays to `target`, cuts everything outside the schedule."""

    def __init__(
        self, listen: tuple[str, int], target: tuple[str, int], schedule: Schedule, out: Any = None
    ) -> None:
        self.target = target
        self.schedule = schedule
        self.out = out or sys.stdout
        self.server = socket.create_server(listen, reuse_port=False)
        self.server.settimeout(POLL)
        self.port: int = self.server.getsockname()[1]
        self.stopping = threading.Event()
        self._pairs: list[tuple[socket.socket, socket.socket]] = []
        self._lock = threading.Lock()
        self.t0 = time.monotonic()

    def say(self, text: str) -> None:
        """One line of the relay's log on stdout."""
        print(f"link: {text} at {time.monotonic() - self.t0:.2f} s", file=self.out, flush=True)

    def run(self) -> None:
        """Relay until `stopping` is set."""
        was_up: bool | None = None
        try:
            while not self.stopping.is_set():
                up = self.schedule.up(time.monotonic() - self.t0)
                if up != was_up:
                    self.say("up" if up else "down")
                    if not up:
                        self.cut()
                    was_up = up
                self._accept(up)
        finally:
            self.cut()
            self.server.close()

    def _accept(self, up: bool) -> None:
        try:
            conn, _ = self.server.accept()
        except TimeoutError:
            return
        if not up:
            _reset(conn)
            return
        try:
            upstream = socket.create_connection(self.target, timeout=2.0)
        except OSError as e:
            self.say(f"target {self.target[0]}:{self.target[1]} unreachable ({e})")
            _reset(conn)
            return
        conn.settimeout(None)
        upstream.settimeout(None)
        for s in (conn, upstream):
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        with self._lock:
            self._pairs.append((conn, upstream))
        for src, dst in ((conn, upstream), (upstream, conn)):
            threading.Thread(target=self._pump, args=(src, dst), daemon=True).start()

    def _pump(self, src: socket.socket, dst: socket.socket) -> None:
        """Copy one direction until either side closes; then close both."""
        try:
            while data := src.recv(65536):
                dst.sendall(data)
        except OSError:
            pass
        self._drop(src, dst)

    def _drop(self, a: socket.socket, b: socket.socket) -> None:
        with self._lock:
            self._pairs = [p for p in self._pairs if a not in p and b not in p]
        _reset(a)
        _reset(b)

    def cut(self) -> None:
        """Close every relayed connection now."""
        with self._lock:
            pairs, self._pairs = self._pairs, []
        for a, b in pairs:
            _reset(a)
            _reset(b)
        if pairs:
            self.say(f"cut {len(pairs)} connection(s)")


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
        help="contact windows or blackouts (default: always up)",
    )
    return p


def link_main(argv: Sequence[str] | None = None) -> ExitCode:
    """`oos link`: parses `argv` and relays until SIGINT/SIGTERM (`ExitCode.OK`).

    Bad input raises (a `ScheduleError` or other ValueError, or an OSError such as a port
    that is taken), reported by `oos.cli.main` as `oos link: error: ...` with
    `ExitCode.BAD_INPUT`."""
    args = build_parser().parse_args(argv)
    schedule = load_schedule(args.schedule) if args.schedule else Schedule()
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
