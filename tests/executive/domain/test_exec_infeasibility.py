"""The infeasibility proofs (domain/infeasibility.py): they refuse what no plan can do, say
why, and never refuse a task made by legal moves (so solvable)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
from fake_kinematics import FakeKinematics
from random_clients import ClientSpec, SeededChooser, random_task

from oos.cli.exit_codes import CommandError, ExitCode
from oos.cli.plan import plan_command
from oos.executive.domain import plan_goals
from oos.executive.domain.infeasibility import enclosed, face_served, proof
from oos.executive.domain.planner import INFEASIBLE
from oos.executive.scenario import parse_scenario, write_scenario
from oos.executive.world.geometry import Cell, Face
from oos.executive.world.pose import ServicerPose

PAYLOADS = {f: "camera" for f in ("+x", "-x", "+y", "-y", "+z")}


def _locked_in() -> dict[str, Any]:
    """B sits on the anchor with its only interface face (-z) against it: no pick can ever
    grasp B. Its goal (under the anchor, turned over) is otherwise a legal place."""
    return {
        "name": "locked-in",
        "modules": [
            {"id": "M0", "cell": [0, 0, 0]},
            {"id": "B", "cell": [0, 0, 1], "payload": PAYLOADS},
            {"id": "C", "cell": [1, 0, 0]},
        ],
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [0, 0, 4], "offset": [0, 0, 0], "orientation": 4},
        "goal": [{"module": "B", "cell": [0, 0, -1], "orientation": [180, 0, 0]}],
    }


def test_a_module_no_face_can_grasp_is_proved_infeasible() -> None:
    sc = parse_scenario(_locked_in())
    why = proof(sc.state, sc.goals, FakeKinematics())
    assert why is not None and why.startswith("goal B: it can never be picked")
    out = plan_goals(sc.state, sc.goals, FakeKinematics())
    assert not out.ok and out.failure is not None and out.failure.startswith(INFEASIBLE)
    assert "B at [0, 0, 1]" in out.failure


def test_oos_plan_exits_3_with_the_proof(tmp_path: Path) -> None:
    path = write_scenario(_locked_in(), tmp_path / "locked.yaml")
    with pytest.raises(CommandError) as got:
        plan_command(path, False, False, lambda sc: FakeKinematics(), out=io.StringIO())
    assert got.value.code == ExitCode.NO_PLAN == 3
    assert "infeasible: goal B: it can never be picked" in got.value.message


def test_a_cell_with_four_fixed_neighbours_is_never_approached() -> None:
    c = (5, 5, 5)
    fixed = {(6, 5, 5): "A", (4, 5, 5): "B", (5, 6, 5): "C"}
    assert not enclosed(c, fixed)
    fixed[(5, 5, 6)] = "D"
    assert enclosed(c, fixed)
    assert not enclosed(c, fixed, ignore="D")  # the module itself does not wall its cell in


class _OnePose:
    """Kinematics whose model reaches every face from one pose only, whose body covers the
    cell `body`; `inverse_complete` as given."""

    def __init__(self, body: Cell, complete: bool) -> None:
        self.pose = ServicerPose((9, 9, 9), (0, 0, 0), 0)
        self.body = body
        self.inverse_complete = complete

    def poses_reaching(self, targets: Sequence[tuple[Cell, Face]]) -> Sequence[ServicerPose]:
        return [self.pose]

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        return cell == self.body


def test_a_face_whose_only_pose_hits_a_fixed_module_is_not_served() -> None:
    anchor: dict[Cell, str] = {(0, 0, 0): "M0"}
    kin: Any = _OnePose((0, 0, 0), complete=True)
    assert not face_served(kin, (2, 0, 0), 0, anchor, True, "B")
    assert face_served(kin, (2, 0, 0), 0, {}, True, "B")
    # Without a complete inverse model a listed pose proves nothing: only the front counts.
    assert face_served(kin, (2, 0, 0), 0, anchor, False, "B")
    assert not face_served(kin, (-1, 0, 0), 0, anchor, False, "B")  # front is the anchor


@pytest.mark.parametrize("seed", range(12))
def test_no_proof_refuses_seeded_large_tasks(seed: int) -> None:
    """The same on bench/random_tasks.py's sizes up to 1000 modules, 9 moves (seeded)."""
    size = (30, 100, 300, 1000)[seed % 4]
    spec = ClientSpec(size, 5, spares=1 + size // 200, payload_one_in=12)
    task = random_task(SeededChooser(f"proof-{seed}"), spec, 3 + seed % 7)
    sc = parse_scenario(task.doc)
    assert proof(sc.state, sc.goals, FakeKinematics()) is None
