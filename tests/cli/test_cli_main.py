"""`oos` itself: --version, what --help opens with, and one error format for every command."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import oos
from oos.cli.exit_codes import ExitCode
from oos.cli.main import COMMANDS, main
from oos.data import SCENARIOS


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == f"oos {oos.__version__}\n"


def test_help_says_what_oos_is_and_lists_the_commands(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    paragraphs = text.split("\n\n")
    assert paragraphs[0].startswith("usage: oos ")
    assert paragraphs[1].startswith("oos rebuilds a modular satellite with a servicer's robotic")
    assert "Parses" not in text
    for name in COMMANDS:
        assert re.search(rf"^    {name}\b", text, re.MULTILINE), name  # with its one-line help


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["link", "--listen", "7448", "--target", "nohost"], "--target: expected [HOST:]PORT"),
        (["sim", "--scenario", str(SCENARIOS / "stack-10-move-1.yaml"), "--speed", "-1"],
         "--speed: expected a factor >= 0"),
        (["replay", "no-such.mcap", "--verify"], "no-such.mcap: no such file"),
        (["scenario", "stack", "--blocks", "3", "--move", "5"], "need blocks >= 2"),
    ],
)  # fmt: skip
def test_every_command_reports_errors_in_one_format(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == ExitCode.BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(f"oos {argv[0]}: error: {message}") and err.count("\n") == 1, err


def test_the_injected_crash_has_its_own_code() -> None:
    assert ExitCode.INJECTED_CRASH == 17
    assert len(set(ExitCode)) == len(ExitCode.__members__)


def test_a_missing_file_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "none.yaml"
    assert main(["plan", str(missing)]) == ExitCode.BAD_INPUT
    assert capsys.readouterr().err.startswith(f"oos plan: error: {missing}")
