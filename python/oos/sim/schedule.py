"""The link simulator's schedule: when the link is up, how each edge goes, and its shaping.

A real radio link does not reset both ends at once when contact ends: it fades, the peers
hear nothing, their publishers block and their leases expire. A cable pulled or a relay
rebooting does reset them. So every edge of the schedule says which it is, and the relay
(oos.sim.link) carries it out on time. The YAML format is in oos/sim/README.md:

    windows:   [{start: 0, end: 5, down: fade}, {start: 12, end: 1e9, up: reset}]
    blackouts: [{start: 5, duration: 7, down: fade, up: resume}]
    latency: 0.25                       # one-way seconds, or {uplink: 0.3, downlink: 0.2}
    rate: {uplink: 2000, downlink: 1e5}  # bytes/s per direction; absent = unlimited

Uplink is ground -> onboard (the relay's listen side to its target), downlink the reverse.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from oos.sim.oracle.scenario import read_yaml


class ScheduleError(ValueError):
    """A schedule file that cannot be used; the message names the entry."""


class Link(StrEnum):
    """What the link does from an edge on."""

    UP = "up"
    """Bytes flow (with the shaping's latency and rate)."""
    CUT = "cut"
    """Down, loudly: every relayed connection is reset (RST) at the edge, and new ones are
    accepted and reset at once, so both peers learn it at once."""
    FADE = "fade"
    """Down, silently: nothing is forwarded either way and nothing is closed; connections
    are held open (new ones too), what was in flight waits. The peers notice only by
    lease expiry or publishers that block, as on a radio link that fades."""


DOWN_EDGES = (Link.CUT.value, Link.FADE.value)
UP_EDGES = ("resume", "reset")
"""How the link comes back: `resume` carries on over the held connections (what waited is
delivered, as TCP retransmits after a fade); `reset` first resets every held connection
(as a link that comes back with a new transport)."""


@dataclass(frozen=True)
class Edge:
    """From `at` s after the start the link is `link`; `reset` (up edges only) resets the
    connections held over a fade first."""

    at: float
    link: Link
    reset: bool = False


@dataclass(frozen=True)
class Direction:
    """Shaping of one direction: one-way latency (s) and rate (bytes/s, None = unlimited)."""

    latency: float = 0.0
    rate: float | None = None


@dataclass(frozen=True)
class Schedule:
    """Contact windows as [start, end) intervals in seconds from the start, sorted and
    disjoint, with the edges they make, and the shaping of each direction."""

    windows: tuple[tuple[float, float], ...] = ((0.0, float("inf")),)
    edges: tuple[Edge, ...] = (Edge(0.0, Link.UP),)
    uplink: Direction = field(default_factory=Direction)
    downlink: Direction = field(default_factory=Direction)

    def up(self, t: float) -> bool:
        """Whether the link is up `t` s after the start."""
        return self.link_at(t) is Link.UP

    def link_at(self, t: float) -> Link:
        """What the link is `t` s after the start."""
        now = self.edges[0].link
        for e in self.edges:
            if e.at > t:
                break
            now = e.link
        return now


@dataclass
class _Window:
    start: float
    end: float
    up: str = "resume"
    down: str = Link.CUT.value


def _num(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or v != v:
        raise ScheduleError(f"{where}: expected seconds, got {v!r}")
    return float(v)


def _word(e: dict[str, Any], key: str, allowed: tuple[str, ...], default: str, where: str) -> str:
    value = e.get(key, default)
    if value not in allowed:
        raise ScheduleError(f"{where}: {key}: expected one of {', '.join(allowed)}, got {value!r}")
    return str(value)


_ENTRY_KEYS = {"start", "end", "duration", "up", "down"}
_TOP_KEYS = {"windows", "blackouts", "latency", "rate"}


def _spans(kind: str, entries: Any, where: str) -> list[_Window]:
    if not isinstance(entries, list):
        raise ScheduleError(f"{where}: {kind}: expected a list")
    spans = []
    for i, e in enumerate(entries):
        w = f"{where}: {kind}[{i}]"
        if not isinstance(e, dict) or "start" not in e:
            raise ScheduleError(f"{w}: expected {{start: S, end: E}} or {{start: S, duration: D}}")
        unknown = sorted(map(str, set(e) - _ENTRY_KEYS))
        if unknown:
            raise ScheduleError(
                f"{w}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_ENTRY_KEYS))})"
            )
        start = _num(e["start"], f"{w}: start")
        end = start + _num(e["duration"], f"{w}: duration") if "duration" in e else None
        if "end" in e:
            end = _num(e["end"], f"{w}: end")
        if end is None or end < start or start < 0:
            raise ScheduleError(f"{w}: needs a start >= 0 and an end (or duration) not before it")
        up = _word(e, "up", UP_EDGES, "resume", w)
        down = _word(e, "down", DOWN_EDGES, Link.CUT.value, w)
        spans.append(_Window(start, end, up, down))
    spans.sort(key=lambda s: (s.start, s.end))
    return spans


def _merge(spans: list[_Window], blackouts: bool) -> list[_Window]:
    """Overlapping spans as one, with the first's start edge and the end edge of the one
    that ends last (a window starts with `up` and ends with `down`, a blackout the reverse)."""
    out: list[_Window] = []
    for s in spans:
        if out and s.start <= out[-1].end:
            last = out[-1]
            if s.end > last.end:
                last.end = s.end
                if blackouts:
                    last.up = s.up
                else:
                    last.down = s.down
        else:
            out.append(_Window(s.start, s.end, s.up, s.down))
    return out


def _windows_of_blackouts(blackouts: list[_Window]) -> tuple[list[_Window], str]:
    """The up windows between blackouts; and how the link is down at 0 if one starts there."""
    up: list[_Window] = []
    t, edge_up, lead = 0.0, "resume", Link.CUT.value
    for b in blackouts:
        if b.start > t:
            up.append(_Window(t, b.start, edge_up, b.down))
        elif b.start == 0.0:
            lead = b.down
        t, edge_up = max(t, b.end), b.up
    up.append(_Window(t, float("inf"), edge_up))
    return up, lead


def _direction(doc: dict[str, Any], key: str, name: str, where: str) -> float | None:
    value = doc.get(key)
    if isinstance(value, dict):
        unknown = sorted(map(str, set(value) - {"uplink", "downlink"}))
        if unknown:
            raise ScheduleError(f"{where}: {key}: unknown key {unknown[0]!r} (uplink, downlink)")
        value = value.get(name)
    if value is None:
        return None
    v = _num(value, f"{where}: {key}: {name}")
    if v < 0 or (key == "rate" and v == 0):
        raise ScheduleError(f"{where}: {key}: {name}: expected a positive number, got {value!r}")
    return v


def shaping(doc: dict[str, Any], where: str) -> tuple[Direction, Direction]:
    """(uplink, downlink) from the `latency` and `rate` keys of a schedule document."""
    out = []
    for name in ("uplink", "downlink"):
        latency = _direction(doc, "latency", name, where)
        out.append(Direction(latency or 0.0, _direction(doc, "rate", name, where)))
    return out[0], out[1]


def parse_schedule(doc: Any, where: str = "schedule") -> Schedule:
    """A schedule from a parsed YAML document (see the module doc); None = always up."""
    if doc is None:
        return Schedule()
    if not isinstance(doc, dict):
        raise ScheduleError(f"{where}: expected a mapping with windows or blackouts")
    unknown = sorted(map(str, set(doc) - _TOP_KEYS))
    if unknown:
        raise ScheduleError(
            f"{where}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_TOP_KEYS))})"
        )
    if "windows" in doc and "blackouts" in doc:
        raise ScheduleError(f"{where}: expected windows or blackouts, not both")
    uplink, downlink = shaping(doc, where)
    lead = Link.CUT.value
    if "windows" in doc:
        windows = _merge(_spans("windows", doc["windows"], where), blackouts=False)
    elif "blackouts" in doc:
        spans = _merge(_spans("blackouts", doc["blackouts"], where), blackouts=True)
        windows, lead = _windows_of_blackouts(spans)
    else:
        windows = [_Window(0.0, float("inf"))]
    windows = [w for w in windows if w.end > w.start]
    edges = [Edge(0.0, Link(lead))]
    for w in windows:
        edges.append(Edge(w.start, Link.UP, reset=w.up == "reset"))
        if w.end != float("inf"):
            edges.append(Edge(w.end, Link(w.down)))
    # Edges at the same instant: the last one holds (an up edge at 0 replaces the initial state).
    merged: list[Edge] = []
    for e in edges:
        if merged and merged[-1].at == e.at:
            merged[-1] = e
        else:
            merged.append(e)
    return Schedule(tuple((w.start, w.end) for w in windows), tuple(merged), uplink, downlink)


def load_schedule(path: str | Path) -> Schedule:
    """Read a schedule YAML file."""
    return parse_schedule(read_yaml(path, ScheduleError), str(path))
