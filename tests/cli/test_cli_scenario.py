"""`oos scenario stack`: YAML to standard output by default, a file or directory with --out."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from oos.cli.exit_codes import ExitCode
from oos.cli.main import main
from oos.executive.scenario import stack_scenario
from oos.executive.scenario.loader import parse_scenario

STACK = ["scenario", "stack", "--blocks", "10", "--move", "9", "--reverse"]


def test_without_out_the_yaml_goes_to_stdout(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(STACK) == ExitCode.OK
    out = capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []  # nothing written into the working directory
    doc = yaml.safe_load(out)
    assert doc == stack_scenario(10, 9, reverse=True)
    assert parse_scenario(doc).name == "stack-10-move-9-reversed"


def test_out_file_and_out_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "deep" / "s.yaml"
    assert main([*STACK, "--out", str(target)]) == ExitCode.OK
    assert capsys.readouterr().out == f"{target}\n"
    assert yaml.safe_load(target.read_text()) == stack_scenario(10, 9, reverse=True)
    assert main([*STACK, "--out", str(tmp_path)]) == ExitCode.OK
    named = tmp_path / "stack-10-move-9-reversed.yaml"
    assert capsys.readouterr().out == f"{named}\n"
    assert named.read_text() == target.read_text()
