"""Regrasps and approach clearances (domain/methods.py): a Move whose grasp cannot serve its
goal puts the module down and picks it again by another face."""

from __future__ import annotations

from typing import Any

from exec_helpers import assert_valid_plan
from fake_kinematics import FakeKinematics

from oos.executive.domain import plan_goals
from oos.executive.scenario import parse_scenario
from oos.executive.world.geometry import FACE_NAMES, Cell, Face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WorldState


class Refusing(FakeKinematics):
    """The geometric stand-in, but IK + collision refuse the faces (cell, world face) of
    `refused`, from every pose (as the real arm does for a face deep among modules)."""

    def __init__(self, refused: set[tuple[Cell, Face]]) -> None:
        super().__init__()
        self.refused = refused

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        if (cell, face) in self.refused:
            return None
        return super().confirm(state, pose, cell, face, held)


def _scenario() -> dict[str, Any]:
    """B stands on the anchor's +x side, to go to its +y side (locking there by its own -y
    face). Where it stands its -x face touches the anchor."""
    return {
        "name": "regrasp",
        "modules": [{"id": "M0", "cell": [0, 0, 0]}, {"id": "B", "cell": [1, 0, 0]}],
        "locks": "all",
        "anchor": "M0",
        "servicer": {"cell": [0, 0, 4], "offset": [0, 0, 0], "orientation": 0},
        "goal": [{"module": "B", "cell": [0, 1, 0], "orientation": [0, 0, 0]}],
    }


def test_a_goal_only_another_face_can_serve_is_reached_by_a_regrasp() -> None:
    """At the goal only B's -x face can be served, and where B stands -x touches the anchor:
    B is picked by another face, put down, and picked again by -x."""
    goal: Cell = (0, 1, 0)
    refused = {(goal, f) for f in range(6) if FACE_NAMES[f] != "-x"}
    doc = _scenario()
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, sc.goals, Refusing(refused))
    steps = assert_valid_plan(doc, out)
    picks = [s for s in steps if s["op"] == "pick"]
    assert [p["module"] for p in picks] == ["B", "B"]
    assert picks[0]["face"] != "-x" and picks[1]["face"] == "-x"
    places = [s for s in steps if s["op"] == "place"]
    assert places[-1]["cell"] == list(goal) and places[0]["cell"] != list(goal)


def test_without_the_refusals_the_move_is_direct() -> None:
    doc = _scenario()
    sc = parse_scenario(doc)
    steps = assert_valid_plan(doc, plan_goals(sc.state, sc.goals, Refusing(set())))
    assert sum(1 for s in steps if s["op"] == "pick") == 1
