"""The ground's fleet view without processes: samples go to their servicer's watcher, the
table has a column per servicer, and the selection flags."""

from __future__ import annotations

import argparse

import pytest
from rich.console import Console

from oos import msgs
from oos.ground.fleet import FleetView, add_fleet_arguments, selection, servicer_of, side_by_side
from oos.msgs.session import add_session_arguments


def status(seq: int, state: msgs.ExecState, goal: str | None = None) -> bytes:
    return msgs.encode(
        msgs.Status(seq=seq, time=1.0, state=state, goal_id=goal, step_index=1, step_total=4)
    )


def render(table: object) -> str:
    console = Console(width=160, record=True)
    console.print(table)
    return console.export_text()


def test_each_servicer_keeps_its_own_seq_and_state() -> None:
    view = FleetView()
    view.take("oos/servicer1/tm/status", status(1, msgs.ExecState.EXECUTING, "g1"))
    view.take("oos/servicer2/tm/status", status(1, msgs.ExecState.DONE, "g2"))
    view.take("oos/servicer2/tm/status", status(3, msgs.ExecState.DONE, "g2"))
    assert view.take("oos/servicer1/tm/status", status(1, msgs.ExecState.EXECUTING, "g1")) is None
    assert view.watchers["servicer1"].gaps() == [] and view.watchers["servicer2"].gaps() == [2]
    assert not view.finished() and view.finished(["servicer2"])
    text = render(view.table())
    assert "servicer1" in text and "servicer2" in text and "executing" in text
    assert "1 msgs, 0 missing" in text and "2 msgs, 1 missing" in text


def test_side_by_side_says_why_a_servicer_has_no_status() -> None:
    st = msgs.decode(status(5, msgs.ExecState.IDLE), msgs.Status)
    text = render(side_by_side({"servicer1": st, "servicer2": "no status within 5 s"}))
    assert "idle" in text and "no status within 5 s" in text


def test_servicer_of_a_key() -> None:
    assert servicer_of("oos/servicer2/tm/event") == "servicer2"
    assert servicer_of("onboard/servicer2/oos/servicer2/tm/event") is None


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(conflict_handler="resolve")
    add_session_arguments(p)
    add_fleet_arguments(p)
    return p


def test_selection_flags() -> None:
    assert selection(parser().parse_args([])) == ["servicer1"]
    args = parser().parse_args(["--servicer", "a", "--servicer", "b", "--servicer", "a"])
    assert selection(args) == ["a", "b"] and args.servicer == "a"
    assert selection(parser().parse_args(["--all"])) is None
    with pytest.raises(ValueError, match="--all and --servicer"):
        selection(parser().parse_args(["--all", "--servicer", "a"]))
    with pytest.raises(ValueError, match="servicer id"):
        selection(parser().parse_args(["--servicer", "a/b"]))
