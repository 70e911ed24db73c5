"""The link schedule: both forms, the edge of every window, shaping, and bad entries."""

from __future__ import annotations

from typing import Any

import pytest

from oos.sim.link_cli import build_parser, shaped
from oos.sim.schedule import Direction, Edge, Link, ScheduleError, parse_schedule


def test_blackouts_make_cut_and_fade_edges_with_their_up_edges() -> None:
    s = parse_schedule(
        {
            "blackouts": [
                {"start": 5, "duration": 2},
                {"start": 10, "end": 12, "down": "fade", "up": "reset"},
                {"start": 11, "end": 13, "up": "resume"},  # overlaps: one blackout 10..13
            ]
        }
    )
    assert s.windows == ((0.0, 5.0), (7.0, 10.0), (13.0, float("inf")))
    assert s.edges == (
        Edge(0.0, Link.UP),
        Edge(5.0, Link.CUT),
        Edge(7.0, Link.UP),
        Edge(10.0, Link.FADE),
        Edge(13.0, Link.UP, reset=False),
    )
    assert s.link_at(10.5) is Link.FADE and s.up(7.0) and not s.up(12.9)


def test_windows_name_their_own_edges_and_start_down() -> None:
    s = parse_schedule(
        {
            "windows": [
                {"start": 2, "end": 5, "down": "fade"},
                {"start": 8, "end": 1e9, "up": "reset"},
            ]
        }
    )
    assert s.edges == (
        Edge(0.0, Link.CUT),
        Edge(2.0, Link.UP),
        Edge(5.0, Link.FADE),
        Edge(8.0, Link.UP, reset=True),
        Edge(1e9, Link.CUT),
    )
    assert not s.up(1.0) and s.up(2.0)


def test_a_blackout_at_zero_starts_the_link_down_its_way() -> None:
    s = parse_schedule({"blackouts": [{"start": 0, "duration": 3, "down": "fade"}]})
    assert s.edges == (Edge(0.0, Link.FADE), Edge(3.0, Link.UP))


def test_old_schedules_mean_what_they_meant() -> None:
    s = parse_schedule({"blackouts": [{"start": 5.0, "duration": 5.0}]})  # oos demo's form
    assert s.edges == (Edge(0.0, Link.UP), Edge(5.0, Link.CUT), Edge(10.0, Link.UP))
    assert s.uplink == s.downlink == Direction()
    assert parse_schedule(None).edges == (Edge(0.0, Link.UP),)


def test_shaping_from_the_file_and_the_flags() -> None:
    s = parse_schedule({"latency": 0.2, "rate": {"downlink": 1000}})
    assert s.uplink == Direction(0.2, None) and s.downlink == Direction(0.2, 1000.0)
    args = build_parser().parse_args(
        ["--listen", "1", "--target", "2", "--latency", "0.1,0.3", "--rate", "500"]
    )
    t = shaped(s, args.latency, args.rate)
    assert t.uplink == Direction(0.1, 500.0) and t.downlink == Direction(0.3, 500.0)
    with pytest.raises(ValueError, match="--rate: expected one or two positive"):
        shaped(s, None, "0")
    with pytest.raises(ValueError, match="--latency"):
        shaped(s, "-1", None)


@pytest.mark.parametrize(
    ("doc", "text"),
    [
        ({"blackouts": [{"start": 1, "duration": 1, "down": "drop"}]}, r"blackouts\[0\]: down"),
        ({"windows": [{"start": 1, "end": 2, "up": "fade"}]}, r"windows\[0\]: up: expected"),
        ({"windows": [{"start": 1, "end": 2, "mode": "fade"}]}, "unknown key 'mode'"),
        ({"windows": [], "blackouts": []}, "not both"),
        ({"latency": {"up": 1}}, "latency: unknown key 'up'"),
        ({"rate": 0}, "rate: uplink: expected a positive"),
        ({"blackouts": [{"start": -1, "duration": 1}]}, "start >= 0"),
        ({"passes": []}, "unknown key 'passes'"),
    ],
)
def test_bad_schedules_name_the_entry(doc: Any, text: str) -> None:
    with pytest.raises(ScheduleError, match=text):
        parse_schedule(doc, "s.yaml")
