"""`oos plan`: exit codes, listing, JSON document, explain output, the one error format."""

from __future__ import annotations

import io
import json
from pathlib import Path

import msgspec
import pytest
from fake_kinematics import FakeKinematics

from oos import msgs
from oos.cli.exit_codes import CommandError, ExitCode
from oos.cli.main import main
from oos.cli.plan import plan_command
from oos.executive.scenario import stack_scenario, write_scenario
from oos.executive.scenario.loader import ScenarioError
from oos.msgs.plan import describe_step


def _run(path: Path, json_out: bool = False, explain: bool = False) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = plan_command(path, json_out, explain, lambda sc: FakeKinematics(), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_plan_listing_and_json(tmp_path: Path) -> None:
    p = write_scenario(stack_scenario(10, 1), tmp_path / "s.yaml")
    code, out, _ = _run(p)
    assert code == ExitCode.OK
    assert out.startswith("plan for stack-10-move-1: 7 steps")
    assert "   2. pick               worker M9 by face" in out
    code, out, err = _run(p, json_out=True, explain=True)
    doc = json.loads(out)
    assert doc["schema"] == "oos.plan/2" and len(doc["steps"]) == 7
    assert "decomposition:" in err and "process_goal()" in err


def test_listing_lines_are_the_steps_described(tmp_path: Path) -> None:
    """The plan listing and the arm node's log label come from one function."""
    p = write_scenario(stack_scenario(6, 2), tmp_path / "s.yaml")
    _, out, _ = _run(p, json_out=True)
    steps = json.loads(out)["steps"]
    _, listing, _ = _run(p)
    lines = listing.splitlines()[1:]
    assert len(lines) == len(steps)
    for i, (line, step) in enumerate(zip(lines, steps, strict=True), 1):
        wire: msgs.Step = msgspec.convert(step, msgs.Step)  # type: ignore[arg-type]
        assert describe_step(wire) == describe_step(step)
        assert line.split(maxsplit=1)[1].split() == describe_step(step).split()
        assert line.startswith(f"{i:4d}. ")


def test_bad_scenario_raises_a_scenario_error(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nmodules: []\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match=str(p)):
        _run(p)


def test_bad_scenario_is_one_error_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Through the command line: exactly `oos plan: error: <file>: ...` on stderr, exit 2."""
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nmodules: []\n", encoding="utf-8")
    assert main(["plan", str(p)]) == ExitCode.BAD_INPUT == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith(f"oos plan: error: {p}: ") and err.count("\n") == 1, err


def test_no_plan_is_no_plan_with_the_reason_and_the_failure_path(tmp_path: Path) -> None:
    doc = stack_scenario(6, 1)
    doc["goal"] = [{"module": "M5", "cell": [2, 5, 0], "orientation": [0, 0, 0]}]
    p = write_scenario(doc, tmp_path / "np.yaml")
    out = io.StringIO()
    with pytest.raises(CommandError) as caught:
        plan_command(p, False, True, lambda sc: FakeKinematics(), out=out)
    e = caught.value
    assert e.code == ExitCode.NO_PLAN and out.getvalue() == ""
    assert e.message.startswith("no plan for") and "lock to" in e.message
    assert e.detail[0] == "failed under:" and len(e.detail) > 1
