"""Scenario validation: every bad entry raises ScenarioError naming file, entry and field."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from oos.executive.scenario import (
    ScenarioError,
    exchange_scenario,
    load_scenario,
    stack_scenario,
    write_scenario,
)
from oos.sim.faults import FaultError, load_faults
from oos.sim.link import ScheduleError, load_schedule


def _doc() -> dict[str, Any]:
    d = stack_scenario(4, 1)
    d["modules"][2]["payload"] = {"+y": "camera"}
    return d


def _edit(path: str, value: Any) -> Any:
    def apply(doc: dict[str, Any]) -> None:
        *parents, last = path.split(".")
        node: Any = doc
        for p in parents:
            node = node[int(p)] if p.isdigit() else node[p]
        if value is _DELETE:
            del node[int(last) if last.isdigit() else last]
        else:
            node[int(last) if last.isdigit() else last] = value

    return apply


_DELETE = object()

CASES = [
    # (edit, expected fragments: entry, field, message)
    (_edit("modules.1.cell", [0, 0, 0]), ["modules[1] (M1)", "cell", "already holds M0"]),
    (_edit("modules.1.cell", [1, 0]), ["modules[1] (M1)", "cell", "3 integers"]),
    (_edit("modules.1.cell", [1, 0, "a"]), ["modules[1] (M1)", "cell", "3 integers"]),
    (_edit("modules.3.orientation", [0, 45, 0]), ["modules[3] (M3)", "orientation", "90"]),
    (_edit("modules.1.id", "M0"), ["modules[1] (M0)", "id", "duplicate"]),
    (_edit("modules.1.id", "worker"), ["modules[1] (worker)", "id", "reserved"]),
    (_edit("modules.1.colour", "red"), ["modules[1]", "colour", "unknown field"]),
    (_edit("modules.1.payload", {"+q": "camera"}), ["modules[1] (M1)", "payload", "+q"]),
    (_edit("anchor", "M9"), ["anchor", "unknown module"]),
    (_edit("goal.0.module", "X7"), ["goal[0]", "module", "unknown module"]),
    (_edit("goal.0.cell", [2, 1, 0]), ["goal[0] (M3)", "cell", "payload 'camera' of M2"]),
    (_edit("goal.0.orientation", [0, 0, 30]), ["goal[0] (M3)", "orientation", "90"]),
    (_edit("servicer.offset", [0, 2, 0]), ["servicer", "offset"]),
    (_edit("servicer.orientation", 9), ["servicer", "orientation"]),
    (_edit("locks", [[["M0", "+x"], ["M2", "-x"]]]), ["locks[0]", "do not touch"]),
    (_edit("locks", [[["M2", "+y"], ["M1", "-y"]]]), ["locks[0]", "face", "payload"]),
    (_edit("locks", [[["M0", "+x"], ["M1", "-x"]]]), ["scenario", "locks", "float"]),
    (_edit("locks", [[["M0", "+q"], ["M1", "-x"]]]), ["locks[0]", "face", "unknown face"]),
    (_edit("name", _DELETE), ["scenario", "name", "missing"]),
    (_edit("edge", -1), ["scenario", "edge", "positive"]),
]


@pytest.mark.parametrize(("edit", "fragments"), CASES)
def test_each_error_names_file_entry_and_field(
    tmp_path: Path, edit: Any, fragments: list[str]
) -> None:
    doc = copy.deepcopy(_doc())
    edit(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert msg.startswith(str(path))
    for f in fragments:
        assert f in msg, msg
    assert isinstance(err.value, ValueError)


def test_anchor_goal_elsewhere_is_refused() -> None:
    doc = _doc()
    doc["goal"] = [{"module": "M0", "cell": [-1, 0, 0]}]
    with pytest.raises(ScenarioError, match=r"goal\[0\] \(M0\): module: M0 is the anchor"):
        from oos.executive.scenario import parse_scenario

        parse_scenario(doc, "x.yaml")


def test_two_goals_in_one_cell_are_refused() -> None:
    doc = stack_scenario(5, 2)
    doc["goal"][1]["cell"] = doc["goal"][0]["cell"]
    with pytest.raises(ScenarioError, match=r"goal\[1\] \(M3\): cell: .* also goal\[0\]"):
        from oos.executive.scenario import parse_scenario

        parse_scenario(doc, "x.yaml")


def _goal_file(path: Path) -> object:
    from oos.ground.station import load_goal

    return load_goal(path, "g1")


@pytest.mark.parametrize(
    ("load", "error"),
    [
        (load_scenario, ScenarioError),
        (_goal_file, ValueError),
        (load_faults, FaultError),
        (load_schedule, ScheduleError),
    ],
)
def test_unreadable_and_non_yaml_files(
    tmp_path: Path, load: Callable[[Path], object], error: type[Exception]
) -> None:
    """Every input file of oos: a missing or broken one is an error naming the file."""
    missing = tmp_path / "missing.yaml"
    with pytest.raises(error, match=f"{missing}: cannot read"):
        load(missing)
    p = tmp_path / "broken.yaml"
    p.write_text("modules: [\n", encoding="utf-8")
    with pytest.raises(error, match=f"{p}: not valid YAML"):
        load(p)


@pytest.mark.parametrize(
    "doc", [stack_scenario(10, 3), stack_scenario(12, 6, True), exchange_scenario()]
)
def test_written_scenarios_load_back(tmp_path: Path, doc: dict[str, Any]) -> None:
    p = write_scenario(doc, tmp_path / f"{doc['name']}.yaml")
    sc = load_scenario(p)
    assert sc.name == doc["name"]
    assert len(sc.state.specs) == len(doc["modules"])
    assert [g.module for g in sc.goals] == [g["module"] for g in doc["goal"]]
    assert yaml.safe_load(p.read_text(encoding="utf-8")) == doc | {"edge": 0.4}


def test_locks_all_locks_every_touching_interface_pair() -> None:
    from oos.executive.scenario import parse_scenario

    sc = parse_scenario(exchange_scenario())
    # 3x3 plate: 12 adjacencies, plus S1-M5: 13 locks = 26 partner entries.
    assert len(sc.state.partner) == 26
