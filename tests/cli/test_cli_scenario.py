"""`oos scenario stack`: YAML to standard output by default, a file or directory with --out."""

from __future__ import annotations

import os
import subprocess
import sys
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


def test_stack_then_plan_from_any_directory(tmp_path: Path, cache_env: dict[str, str]) -> None:
    """`oos scenario stack ... > s.yaml && oos plan s.yaml` in an empty directory elsewhere:
    the scenario names its arm by name, so nothing depends on the working directory."""
    env = {**os.environ, **cache_env}
    where = tmp_path / "elsewhere"
    where.mkdir()
    oos = [sys.executable, "-m", "oos"]
    stack = subprocess.run([*oos, *STACK], cwd=where, env=env, capture_output=True, timeout=60)
    assert stack.returncode == 0, stack.stderr
    (where / "s.yaml").write_bytes(stack.stdout)
    plan = subprocess.run(
        [*oos, "plan", "s.yaml"], cwd=where, env=env, capture_output=True, text=True, timeout=120
    )
    assert plan.returncode == 0, plan.stderr
    assert plan.stdout.startswith("plan for stack-10-move-9-reversed: ")
    assert sorted(p.name for p in where.iterdir()) == ["s.yaml"]
