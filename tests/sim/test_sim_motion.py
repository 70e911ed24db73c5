"""The arm stub's motion check (oos.sim.motion): planned paths pass it, colliding ones fail
the step with EXECUTION_ERROR naming the link and the module (that the executive replans
around such a failure is tests/executive/node/test_exec_core.py's).

No Zenoh here: the stub's `GroundTruth` is driven directly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from oos import kin_core, msgs
from oos.data import ARMS, SCENARIOS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.motion import motion_for
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import step_message
from oos.executive.scenario.loader import load_scenario
from oos.sim import oracle
from oos.sim.faults import FaultPlan
from oos.sim.motion import ArmMotion
from oos.sim.truth import GroundTruth

SCENARIO = SCENARIOS / "stack-10-move-1.yaml"
ARM = kin_core.load_arm(ARMS / "lwr4.yaml")
OFF_STOW = (-2.769, 1.442, 0.251, -0.471, 0.285, 0.928, -0.703)
"""A free configuration at the start pose of stack-10-move-1 whose straight way to the stow
hits module M1 with link a4 (found once by a seeded search; a planned way exists)."""


@pytest.fixture(scope="module")
def model(sim_env: dict[str, str]) -> kin_core.WorkspaceModel:
    db = Path(sim_env["OOS_CACHE_DIR"]) / "workspace.sqlite"
    got, _ = kin_core.workspace.load_or_build(ARM, db)
    return got


def truth(model: kin_core.WorkspaceModel, joints: tuple[float, ...] | None = None) -> GroundTruth:
    t = GroundTruth(oracle.World(oracle.read_scenario(SCENARIO)), oracle.ArmChecks(ARM, model),
                    FaultPlan())  # fmt: skip
    if joints is not None:
        assert t.motion is not None
        t.motion.joints, t.joints = np.array(joints), joints
    return t


def plan(model: kin_core.WorkspaceModel, motion: bool) -> list[msgs.Step]:
    sc = load_scenario(SCENARIO)
    kin = ArmKinematics(ARM, model)
    out = plan_goals(sc.state, sc.goals, kin, motion=motion_for(kin) if motion else None)
    assert out.steps is not None, out.failure
    return [step_message(s) for s in out.steps]


def test_every_planned_path_passes_the_stub(model: kin_core.WorkspaceModel) -> None:
    t = truth(model)
    steps = plan(model, motion=True)
    for i, step in enumerate(steps):
        got = t.execute(f"c{i}", step)
        assert got.ok, (i, got.message)
    assert t.violations == []
    joints = tuple(float(q) for q in np.round(ARM.stow, 6))
    for s in steps:  # each path runs from where the last step left the arm to the next
        if isinstance(s, msgs.Pick | msgs.Place):
            assert (s.path == () and s.joints == joints) or s.path[-1] == s.joints, s
            assert s.path == () or s.path[0] == joints, s
            joints = s.joints


def test_a_colliding_path_fails_with_the_link_and_the_module(
    model: kin_core.WorkspaceModel,
) -> None:
    t = truth(model, OFF_STOW)
    first = plan(model, motion=True)[0]  # planned from the stow: the arm stays stowed
    assert isinstance(first, msgs.PositionServicer) and len(first.path) == 1
    before = t.snapshot()
    got = t.execute("c0", first)
    assert got.code == msgs.ReplyCode.EXECUTION_ERROR
    assert got.fault == msgs.MotionCollision(part="link a4", obstacle="module M1")
    assert "link a4 hits module M1" in got.message
    assert t.snapshot() == before and t.executed == []  # nothing moved


def test_a_plan_without_paths_collides_somewhere(model: kin_core.WorkspaceModel) -> None:
    t = truth(model)
    codes = [t.execute(f"c{i}", s).code for i, s in enumerate(plan(model, motion=False))]
    assert msgs.ReplyCode.EXECUTION_ERROR in codes


def test_a_place_must_land_the_module_square() -> None:
    """A grasp that holds the module at the gripper point, not in front of it: the place
    joints would leave it out of its cell, and the stub says so."""
    world = oracle.World(oracle.read_scenario(SCENARIO))
    arm = ArmMotion(ARM, 0.4)
    pick = msgs.Pick(arm="worker", module="M9", face="+x", joints=tuple(arm.joints.tolist()))
    arm.grasp = kin_core.GraspedModule(np.eye(4), [0.4] * 3, 9)  # held at the gripper point
    place = msgs.Place(arm="worker", module="M9", cell=(9, 0, 0), orientation=(0, 0, 0),
                       joints=pick.joints)  # fmt: skip
    world.grasp = ("M9", "+x")
    got = arm._landing(world, place, np.eye(4), arm.joints)
    assert got is not None and "M9" in got and "[9, 0, 0]" in got


def test_a_carried_module_swept_through_a_module_fails_naming_both(
    model: kin_core.WorkspaceModel,
) -> None:
    """The servicer moves with M9 still in the gripper: straight, M9 would be dragged sideways
    through its neighbour; the planned detour takes it out first. The arm rides along at its
    joints, so the stub checks the links and M9 at samples of the body's way."""
    steps = plan(model, motion=True)
    assert [type(s).__name__ for s in steps[1:4]] == ["Pick", "Unlock", "PositionServicer"]
    pick, ride = steps[1], steps[3]
    assert isinstance(pick, msgs.Pick) and isinstance(ride, msgs.PositionServicer)
    assert ride.via != ()  # the straight way is refused by the planner as well
    t = truth(model)
    for i, s in enumerate(steps[:3]):
        assert t.execute(f"c{i}", s).ok
    before = t.snapshot()
    got = t.execute("straight", msgs.PositionServicer(pose=ride.pose, path=ride.path))
    assert got.code == msgs.ReplyCode.EXECUTION_ERROR, got.message
    assert isinstance(got.fault, msgs.MotionCollision)
    assert got.fault.part == f"grasped module {pick.module}"
    hit = got.fault.obstacle.removeprefix("module ")
    assert hit != got.fault.obstacle and hit != pick.module, got.fault
    assert f"grasped module {pick.module} hits module {hit}" in got.message
    assert t.snapshot() == before  # nothing moved
    assert t.execute("planned", ride).ok  # the planned detour passes
