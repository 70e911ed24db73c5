"""A scenario's `arm:`: a packaged arm by name, or a path relative to the scenario file's
folder; never looked up in the working directory or the folders above."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest

from oos import kin_core
from oos.data import ARMS, DEFAULT_ARM, arm_names, packaged_arm
from oos.executive.domain.arm_files import kinematics_for
from oos.executive.domain.planner import plan_scenario
from oos.executive.scenario import (
    ScenarioError,
    load_scenario,
    parse_scenario,
    stack_scenario,
    write_scenario,
)
from oos.kin_core import workspace


def _write(path: Path, arm: Any = None, blocks: int = 6, move: int = 1) -> Path:
    doc = stack_scenario(blocks, move)
    if arm is None:
        del doc["arm"]
    else:
        doc["arm"] = arm
    return write_scenario(doc, path)


@pytest.fixture(scope="module")
def db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A workspace cache with the LWR 4+ model, built once for the planning tests."""
    path = tmp_path_factory.mktemp("cache") / "workspace.sqlite"
    workspace.load_or_build(kin_core.load_arm(packaged_arm("lwr4")), path)
    return path


def test_packaged_names_and_the_default() -> None:
    assert {"lwr4", "iiwa7"} <= set(arm_names())
    for name in ("lwr4", "iiwa7"):
        doc = stack_scenario(4, 1) | {"arm": name}
        assert parse_scenario(doc).arm == ARMS / f"{name}.yaml"
    written = stack_scenario(4, 1)
    assert written["arm"] == "lwr4"  # what `oos scenario stack` writes
    del written["arm"]
    assert parse_scenario(written).arm == packaged_arm(DEFAULT_ARM)


def test_a_scenario_written_elsewhere_plans_from_another_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, db: Path
) -> None:
    """The issue's case: written with --out ../elsewhere/s.yaml, planned from there."""
    here, elsewhere = tmp_path / "here", tmp_path / "elsewhere"
    here.mkdir()
    monkeypatch.chdir(here)
    _write(Path("../elsewhere/s.yaml"), "lwr4", blocks=10, move=2)
    monkeypatch.chdir(elsewhere)
    sc = load_scenario("s.yaml")
    assert sc.arm == packaged_arm("lwr4")
    outcome = plan_scenario(sc, kinematics_for(sc, db))
    assert outcome.steps is not None, outcome.failure
    assert sum(1 for s in outcome.steps if s["op"] == "pick") == 2


def test_a_relative_path_is_read_from_the_scenario_s_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, db: Path
) -> None:
    folder = tmp_path / "mission"
    (folder / "arms").mkdir(parents=True)
    shutil.copy(packaged_arm("lwr4"), folder / "arms" / "x.yaml")
    shutil.copy(packaged_arm("iiwa7"), folder / "lwr4.yaml")  # a path: ends in .yaml
    _write(folder / "s.yaml", "arms/x.yaml")
    _write(folder / "t.yaml", "lwr4.yaml")
    other = tmp_path / "other"
    other.mkdir()
    monkeypatch.chdir(other)
    sc = load_scenario(Path("../mission/s.yaml"))
    assert sc.arm == (folder / "arms" / "x.yaml").resolve() and sc.arm.is_absolute()
    assert load_scenario(folder / "t.yaml").arm == (folder / "lwr4.yaml").resolve()
    outcome = plan_scenario(sc, kinematics_for(sc, db))
    assert outcome.steps is not None, outcome.failure


def test_an_absolute_path_is_used_as_it_is(tmp_path: Path) -> None:
    arm = tmp_path / "arms" / "mine.yaml"
    arm.parent.mkdir()
    shutil.copy(packaged_arm("iiwa7"), arm)
    assert load_scenario(_write(tmp_path / "a" / "b" / "s.yaml", str(arm))).arm == arm


def test_no_lookup_in_the_working_directory_or_the_parents(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An arm file next to the working directory or in a folder above the scenario is not
    the scenario's arm: only its own folder counts."""
    (tmp_path / "arms").mkdir()
    shutil.copy(packaged_arm("lwr4"), tmp_path / "arms" / "x.yaml")
    path = _write(tmp_path / "deep" / "s.yaml", "arms/x.yaml")
    monkeypatch.chdir(tmp_path)  # arms/x.yaml exists here, and in the scenario's parent
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: scenario: arm: no such file 'arms/x.yaml'"), msg
    assert str(tmp_path / "deep" / "arms" / "x.yaml") in msg  # where it looked
    assert "packaged arms: " + ", ".join(arm_names()) in msg


@pytest.mark.parametrize(
    ("arm", "says"),
    [
        ("lwr5", "unknown arm 'lwr5'"),
        ("LWR4", "unknown arm 'LWR4'"),
        ("", "expected a packaged arm name or an arm file, got ''"),
        (7, "expected a packaged arm name or an arm file, got 7"),
        ("arms/none.yaml", "no such file 'arms/none.yaml'"),
    ],
)
def test_a_bad_arm_names_file_field_and_choices(tmp_path: Path, arm: Any, says: str) -> None:
    path = _write(tmp_path / "bad.yaml", arm)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: scenario: arm: {says}"), msg
    assert "packaged arms: iiwa7, lwr4" in msg
