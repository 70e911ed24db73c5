"""A ground station of several servicers: which ones (`--servicer` more than once, or
`--all`), their telemetry kept apart, and their state side by side.

`FleetView` keeps one `GroundWatcher` per servicer, fed by namespace (`oos/<id>/tm/*`).
`follow_fleet` draws them as a table, one column per servicer, above the events of all of
them; with `--all`, a servicer counts from the moment its executive's liveliness token is
seen, and the ground station then holds the `ground` token in its namespace (so that
executive delivers the telemetry it buffered). `query_fleet` asks every executive there is
for its status (`oos ground status --all`).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import zenoh
from rich.console import Console
from rich.live import Live
from rich.table import Table

from oos import msgs
from oos.ground.watcher import GroundWatcher
from oos.msgs import keys
from oos.msgs.plan import describe_step

if TYPE_CHECKING:
    from oos.security import Signer

ROOT = "oos"
"""The first chunk of every servicer's namespace (`keys.namespace(id)` is `oos/<id>`)."""
EVERY_TM = f"{ROOT}/*/tm/*"
EVERY_EXECUTIVE = f"{ROOT}/*/alive/executive"
EVERY_ROUTER = f"{ROOT}/*/alive/router-$*"


def add_fleet_arguments(parser: argparse.ArgumentParser) -> None:
    """`--servicer ID` (repeatable) and `--all`, in place of the session's one `--servicer`
    (the parser must have been made with `conflict_handler="resolve"`)."""
    parser.add_argument(
        "--servicer",
        action="append",
        dest="servicers",
        default=None,
        metavar="ID",
        help="servicer id (repeatable: several side by side; default servicer1)",
    )
    parser.add_argument(
        "--all", action="store_true", help="every servicer whose executive is reachable"
    )


def selection(args: argparse.Namespace) -> list[str] | None:
    """The servicers chosen (None: all); sets `args.servicer` to the first for the nodes'
    single-servicer helpers."""
    if args.all and args.servicers:
        raise ValueError("--all and --servicer: give one or the other")
    chosen = None if args.all else list(dict.fromkeys(args.servicers or ["servicer1"]))
    for s in chosen or ():
        keys.namespace(s)  # a bad id is bad input
    args.servicer = chosen[0] if chosen else "servicer1"
    return chosen


def servicer_of(key: str) -> str | None:
    """`servicer1` of `oos/servicer1/...`."""
    parts = key.split("/")
    return parts[1] if len(parts) > 2 and parts[0] == ROOT else None


@dataclass
class FleetView:
    """The telemetry of several servicers, each in `seq` order, kept apart."""

    watchers: dict[str, GroundWatcher] = field(default_factory=dict)
    last_event: dict[str, str] = field(default_factory=dict)

    def add(self, servicer: str) -> GroundWatcher:
        return self.watchers.setdefault(servicer, GroundWatcher())

    def take(self, key: str, payload: bytes) -> tuple[str, object] | None:
        """Feeds one sample to its servicer's watcher: (servicer, message) or None."""
        s = servicer_of(key)
        if s is None:
            return None
        msg = self.add(s).take(key, payload)
        if isinstance(msg, msgs.Event):
            self.last_event[s] = f"{msg.kind}: {msg.message}"
        return (s, msg) if msg is not None else None

    def finished(self, servicers: Sequence[str] | None = None) -> bool:
        """Every servicer named (default: every one seen, at least one) ended its goal."""
        names = list(servicers) if servicers is not None else list(self.watchers)
        return bool(names) and all(
            s in self.watchers and self.watchers[s].finished() for s in names
        )

    def table(self, title: str = "") -> Table:
        """One column per servicer: its status, then its telemetry and last event."""
        names = sorted(self.watchers)
        ws = [self.watchers[s] for s in names]
        extra = {
            "telemetry": [f"{len(w.seen)} msgs, {len(w.gaps())} missing" for w in ws],
            "last event": [self.last_event.get(s, "-")[:60] for s in names],
        }
        statuses: dict[str, msgs.Status | str | None] = {s: self.watchers[s].status for s in names}
        return side_by_side(statuses, extra, title)


_STATUS_ROWS: tuple[tuple[str, Callable[[msgs.Status], str]], ...] = (
    ("state", lambda st: str(st.state)),
    ("goal", lambda st: st.goal_id or "-"),
    ("step", lambda st: f"{st.step_index}/{st.step_total}"),
    ("next", lambda st: describe_step(st.current_step) if st.current_step else "-"),
    ("replans", lambda st: str(st.replans)),
    ("links", lambda st: " ".join(f"{k}:{v}" for k, v in sorted(st.links.items()))),
    ("detail", lambda st: st.detail or "-"),
)


def side_by_side(
    statuses: dict[str, msgs.Status | str | None],
    extra: dict[str, list[str]] | None = None,
    title: str = "",
) -> Table:
    """A table with one column per servicer: the rows of its status (a string in place of
    a status says why there is none), then the `extra` rows (one cell per servicer)."""
    t = Table(title=title or None)
    t.add_column("", style="bold")
    names = list(statuses)
    for s in names:
        t.add_column(s)
    for label, cell in _STATUS_ROWS:
        row = []
        for s in names:
            st = statuses[s]
            if isinstance(st, msgs.Status):
                row.append(cell(st))
            else:
                row.append((st or "-") if label == "state" else "-")
        t.add_row(label, *row)
    for label, cells in (extra or {}).items():
        t.add_row(label, *cells)
    return t


class FleetStation:
    """The Zenoh side of a fleet ground station: subscriptions and `ground` tokens."""

    def __init__(self, session: zenoh.Session, servicers: Sequence[str] | None) -> None:
        self.session = session
        self.servicers = servicers
        self.tokens: dict[str, zenoh.LivelinessToken] = {}
        tm = [keys.all_tm(keys.namespace(s)) for s in servicers] if servicers else [EVERY_TM]
        # Subscribe before announcing: an executive delivers what it buffered when it sees
        # the token, so the subscription must reach it first.
        self.subs = [session.declare_subscriber(k) for k in tm]
        self.execs = session.liveliness().declare_subscriber(EVERY_EXECUTIVE, history=True)
        for s in servicers or ():
            self.hold(s)

    def hold(self, servicer: str) -> None:
        if servicer not in self.tokens:
            ns = keys.namespace(servicer)
            self.tokens[servicer] = self.session.liveliness().declare_token(
                keys.alive(msgs.GROUND_NODE, ns)
            )

    def poll(self, view: FleetView) -> list[tuple[str, object]]:
        """What arrived since the last call, fed to `view`."""
        while (a := self.execs.try_recv()) is not None:
            s = servicer_of(str(a.key_expr))
            if s is not None and a.kind == zenoh.SampleKind.PUT:
                view.add(s)
                if self.servicers is None:
                    self.hold(s)
        got: list[tuple[str, object]] = []
        for sub in self.subs:
            while (x := sub.try_recv()) is not None:
                r = view.take(str(x.key_expr), x.payload.to_bytes())
                if r is not None:
                    got.append(r)
        return got

    def close(self) -> None:
        for t in self.tokens.values():
            t.undeclare()  # type: ignore[no-untyped-call]
        self.tokens.clear()


def follow_fleet(
    station: FleetStation,
    view: FleetView,
    console: Console,
    timeout: float,
    until_done: bool = True,
    quiet: tuple[str, ...] = ("step_started", "step_succeeded"),
) -> bool:
    """Feeds `view` and draws it until every servicer's goal ends (if `until_done`) or
    `timeout` s pass (0: never); events print above the table. False on timeout."""
    end = time.monotonic() + timeout if timeout else float("inf")
    for s in station.servicers or ():
        view.add(s)
    with Live(view.table(), console=console, refresh_per_second=4, transient=False) as live:
        while not (until_done and view.finished(station.servicers)):
            if time.monotonic() > end:
                return False
            got = station.poll(view)
            for s, msg in got:
                if isinstance(msg, msgs.Event) and msg.kind not in quiet:
                    live.console.print(
                        f"  [dim]{s} {msg.seq:>4}[/dim] {msg.kind:<18} {msg.message}"
                    )
            if got:
                live.update(view.table())
            else:
                time.sleep(0.02)
        live.update(view.table())
    return True


def query_fleet(
    session: zenoh.Session,
    servicers: Sequence[str] | None,
    timeout: float,
    signer: Signer | None = None,
) -> dict[str, msgs.Status | str]:
    """Each servicer's status (or why there is none); with None, every servicer whose
    executive's liveliness token can be seen. `signer` signs each query (one key for the
    fleet: each executive keeps its own window)."""
    from oos.ground.station import StationError, query_status

    if servicers is None:
        found = session.liveliness().get(EVERY_EXECUTIVE, timeout=timeout)
        servicers = sorted(
            {s for r in found if r.ok is not None and (s := servicer_of(str(r.ok.key_expr)))}
        )
    out: dict[str, msgs.Status | str] = {}
    for s in servicers:
        try:
            out[s] = query_status(session, keys.namespace(s), timeout, signer)
        except StationError as e:
            out[s] = str(e)
    return out


def routers_seen(session: zenoh.Session, timeout: float = 2.0) -> dict[str, list[str]]:
    """servicer -> the routers whose token is in its namespace (oos router)."""
    out: dict[str, list[str]] = {}
    for r in session.liveliness().get(EVERY_ROUTER, timeout=timeout):
        if r.ok is None:
            continue
        key = str(r.ok.key_expr)
        s = servicer_of(key)
        if s is not None:
            out.setdefault(s, []).append(key.rsplit("/router-", 1)[-1])
    return {s: sorted(v) for s, v in out.items()}


__all__ = [
    "FleetStation",
    "FleetView",
    "add_fleet_arguments",
    "follow_fleet",
    "query_fleet",
    "routers_seen",
    "selection",
    "servicer_of",
    "side_by_side",
]
