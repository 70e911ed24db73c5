"""scenario_cli: exit codes, listing, JSON document, explain output."""

from __future__ import annotations

import io
import json
from pathlib import Path

from fake_kinematics import FakeKinematics

from oos.cli.exit_codes import ExitCode
from oos.cli.scenario_cli import plan_command, stack_command
from oos.executive.scenario import stack_scenario, write_scenario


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
    assert doc["schema"] == "oos.plan/1" and len(doc["steps"]) == 7
    assert "decomposition:" in err and "process_goal()" in err


def test_bad_input_exits_2(tmp_path: Path) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text("name: x\nmodules: []\n", encoding="utf-8")
    code, _, err = _run(p)
    assert code == ExitCode.BAD_INPUT and str(p) in err


def test_no_plan_exits_3_with_reason(tmp_path: Path) -> None:
    doc = stack_scenario(6, 1)
    doc["goal"] = [{"module": "M5", "cell": [2, 5, 0], "orientation": [0, 0, 0]}]
    p = write_scenario(doc, tmp_path / "np.yaml")
    code, out, err = _run(p, explain=True)
    assert code == ExitCode.NO_PLAN and out == ""
    assert "no plan for" in err and "lock to" in err and "failed under:" in err


def test_stack_command_writes_a_loadable_file(tmp_path: Path) -> None:
    assert stack_command(12, 3, True, tmp_path) == ExitCode.OK
    p = tmp_path / "stack-12-move-3-reversed.yaml"
    assert p.exists()
    assert _run(p)[0] == ExitCode.OK
    assert stack_command(3, 5, False, tmp_path, err=io.StringIO()) == ExitCode.BAD_INPUT
