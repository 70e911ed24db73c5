"""Arm motion of task plans (domain.motion): every path is free under the stub's own check,
a place lands its module square, a step whose motion is refused makes the planner look
elsewhere, and without a motion planner the task plan is what it was."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pytest
import yaml

from oos import kin_core
from oos.data import ARMS, SCENARIOS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.motion import Blocked, MotionPlanner, MotionStart
from oos.executive.domain.motion_geometry import body_route
from oos.executive.domain.operators import Operators
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import apply_step, step_message
from oos.executive.scenario.goals import Goal
from oos.executive.scenario.loader import parse_scenario
from oos.executive.world.geometry import face_index, world_face
from oos.executive.world.pose import ServicerPose
from oos.kin_core import workspace
from oos.sim import oracle
from oos.sim.motion import ArmMotion

ARM = kin_core.load_arm(ARMS / "lwr4.yaml")


@pytest.fixture(scope="module")
def kin(tmp_path_factory: pytest.TempPathFactory) -> ArmKinematics:
    model, _ = workspace.load_or_build(ARM, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return ArmKinematics(ARM, model)


def scenario(name: str) -> dict[str, Any]:
    doc: dict[str, Any] = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    return doc


def planned(doc: dict[str, Any], kin: ArmKinematics, motion: Any) -> list[dict[str, Any]]:
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, sc.goals, kin, motion=motion)
    assert out.steps is not None, out.failure
    return out.steps


def stub_refusals(doc: dict[str, Any], steps: Sequence[dict[str, Any]]) -> list[str]:
    """What the arm stub's motion check (oos.sim.motion, in the scenario's true world)
    refuses of `steps`, in order; each step is applied by the oracle's rules after."""
    world = oracle.World(doc)
    arm = ArmMotion(ARM, float(doc.get("edge", 0.4)))
    refused = []
    for i, s in enumerate(steps):
        got = arm.follow(world, step_message(s))
        if got is not None:
            refused.append(f"step {i} {s['op']}: {got.message}")
        verdict = oracle.apply_step(world, s)
        assert verdict.reason is None, verdict.reason
    return refused


@pytest.mark.parametrize("name", ["stack-10-move-3-reversed", "exchange-plate-3x3"])
def test_every_path_of_a_plan_is_free_under_the_stubs_check(kin: ArmKinematics, name: str) -> None:
    doc = scenario(name)
    steps = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    assert stub_refusals(doc, steps) == []  # collisions, and places that land off the grid
    moving = [s for s in steps if s["op"] in ("pick", "place", "position_servicer")]
    assert all("path" in s for s in moving)


def test_the_same_plan_without_paths_collides(kin: ArmKinematics) -> None:
    doc = scenario("stack-10-move-3-reversed")
    assert stub_refusals(doc, planned(doc, kin, None)) != []


def test_without_motion_the_task_plan_is_unchanged(kin: ArmKinematics) -> None:
    doc = scenario("stack-10-move-3")
    plain = planned(doc, kin, None)
    assert all("path" not in s for s in plain)
    moved = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    strip = [{k: v for k, v in s.items() if k not in ("path", "via", "joints")} for s in moved]
    assert strip == [{k: v for k, v in s.items() if k != "joints"} for s in plain]


class RefuseFirstPick:
    """A MotionPlanner that refuses the first pick of the first plan it sees from that
    plan's pose (as a failed RRTConnect would), then plans for real."""

    def __init__(self, inner: MotionPlanner) -> None:
        self.inner = inner
        self.stow = inner.stow
        self.arm = inner.arm
        self.refused: tuple[ServicerPose, tuple[int, int, int], int, None] | None = None

    def paths(self, start: MotionStart, steps: Sequence[dict[str, Any]]) -> Any:
        if self.refused is not None:
            return self.inner.paths(start, steps)
        pose = start.pose
        for s in steps:
            if s["op"] == "position_servicer":
                pose = ServicerPose.from_json(s["pose"])
            if s["op"] == "pick":
                cell, rot = start.modules[s["module"]]
                self.refused = (pose, cell, world_face(rot, face_index(s["face"])), None)
                return Blocked(self.refused, "step: no path within 2000 RRTConnect iterations")
        raise AssertionError("a plan without a pick")


def test_a_refused_motion_makes_the_planner_use_another_pose(kin: ArmKinematics) -> None:
    doc = scenario("stack-10-move-3")
    refuse = RefuseFirstPick(MotionPlanner(ARM, kin.edge))
    sc = parse_scenario(doc)
    out = plan_goals(sc.state, sc.goals, kin, motion=refuse)  # type: ignore[arg-type]
    assert out.steps is not None, out.failure
    assert out.motion_blocks == ["step: no path within 2000 RRTConnect iterations"]
    assert refuse.refused is not None
    pose0 = refuse.refused[0]
    pose = ServicerPose.from_json(doc["servicer"])
    picks_from = []
    for s in out.steps:
        if s["op"] == "position_servicer":
            pose = ServicerPose.from_json(s["pose"])
        if s["op"] == "pick":
            picks_from.append(pose)
    assert pose0 not in picks_from[:1]  # the first pick comes from elsewhere now
    assert stub_refusals(doc, out.steps) == []


def test_a_place_is_turned_about_the_gripper_only(kin: ArmKinematics) -> None:
    """The task plan's place joints leave the roll about the face free; motion turns the last
    joint (the gripper's own axis) so that the module sits square in its cell with its
    orientation (the stub checks that landing in the test above); the other joints stay."""
    doc = scenario("stack-10-move-3-reversed")
    plain = planned(doc, kin, None)
    moved = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    pairs = [
        (a, b)
        for a, b in zip(plain, moved, strict=False)
        if a["op"] == b["op"] == "place" and (a["module"], a["cell"]) == (b["module"], b["cell"])
    ]
    turned = [(a, b) for a, b in pairs if a["joints"] != b["joints"]]
    assert turned and all(a["joints"][:6] == b["joints"][:6] for a, b in turned)


def test_a_plan_that_starts_carrying_after_the_servicer_moved(kin: ArmKinematics) -> None:
    """Replanned after the servicer carried M9 along the stack (a link loss, a restart):
    the module is in front of the gripper, not in its old cell, and the place lands it."""
    doc = scenario("stack-10-move-1")
    steps = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    assert [s["op"] for s in steps[:4]] == ["position_servicer", "pick", "unlock",
                                             "position_servicer"]  # fmt: skip
    sc = parse_scenario(doc)
    ops = Operators(kin)
    for s in steps[:4]:
        assert apply_step(ops, sc.state, step_message(s))
    out = plan_goals(sc.state, sc.goals, kin, motion=MotionPlanner(ARM, kin.edge),
                     joints=steps[1]["joints"])  # fmt: skip
    assert out.steps is not None, out.failure
    assert out.steps[0]["op"] == "place" and out.motion_blocks == []


def test_a_plan_that_starts_at_the_face_just_let_go(kin: ArmKinematics) -> None:
    """Replanned right after a place and the gripper's unlock: the arm starts at the placed
    module's face, which it may touch and leaves along its normal."""
    doc = scenario("stack-10-move-1")
    steps = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    assert steps[-1]["op"] == "unlock" and steps[-3]["op"] == "place"
    sc = parse_scenario(doc)
    ops = Operators(kin)
    for s in steps:
        assert apply_step(ops, sc.state, step_message(s))
    back = (Goal("M8", (-2, 0, 0), 0),)  # first the servicer moves: the arm stows
    out = plan_goals(sc.state, back, kin, motion=MotionPlanner(ARM, kin.edge),
                     joints=steps[-3]["joints"])  # fmt: skip
    assert out.steps is not None, out.failure
    assert out.motion_blocks == []


@pytest.mark.parametrize("name", ["stack-10-move-1", "stack-10-move-3-reversed"])
def test_routes_while_carrying_pass_the_stubs_check(kin: ArmKinematics, name: str) -> None:
    """A carrying arm rides along the body's move at its joints: the planner's route keeps
    the links and the carried module clear too (the stub checks them along the way), and
    where the body alone could go straight it takes the module out first."""
    doc = scenario(name)
    steps = planned(doc, kin, MotionPlanner(ARM, kin.edge))
    assert stub_refusals(doc, steps) == []
    world = oracle.World(doc)
    pose = ServicerPose.from_json(doc["servicer"])
    detours = 0
    for s in steps:
        if s["op"] == "position_servicer" and world.grasp is not None:
            held = world.grasp[0]
            cells = [(c[0], c[1], c[2]) for m, c in world.at.items() if m != held]
            body_alone = body_route(
                ARM.model, cells, kin.edge, pose, ServicerPose.from_json(s["pose"])
            )
            detours += body_alone == [] and s["via"] != []
        if s["op"] == "position_servicer":
            pose = ServicerPose.from_json(s["pose"])
        assert oracle.apply_step(world, s).reason is None
    if name == "stack-10-move-1":
        assert detours >= 1
