"""The arm motion planner from Python: the straight path when it is free, a sampled path round
a module that blocks it (checked again by the checker), retreat and approach through the stow
configuration, the grasped module carried round a neighbour, determinism, failures."""

import numpy as np
import pytest
from numpy.typing import NDArray

from oos import kin_core
from oos.data import ARMS

ARM = kin_core.load_arm(ARMS / "lwr4.yaml").model
EDGE = 0.4
BASE = kin_core.base_transform([0, 0, 0], 0, 0, EDGE)  # the identity
M, N, B = 1, 2, 3  # module ids


def client(blocker: bool = True) -> kin_core.CollisionScene:
    """Modules M at cell (2, 0, 2) and N at (0, 2, 2), and (`blocker`) B at (1, 1, 2), between
    the faces -x of M and -y of N, on the way of the arm sweeping from one to the other."""
    occupancy = kin_core.CellOccupancy()
    occupancy.occupy([2, 0, 2], M)
    occupancy.occupy([0, 2, 2], N)
    if blocker:
        occupancy.occupy([1, 1, 2], B)
    scene = kin_core.CollisionScene(ARM)
    kin_core.add_module_boxes(scene, occupancy, [0, 0, 0], EDGE)
    return scene


def grasp_m() -> NDArray[np.float64]:
    """Joints grasping face -x of M; turned by 90 deg about the base's z axis they grasp face
    -y of N."""
    seed = np.array([0, -0.3, 0, 1.9, 0, -0.1, 0])
    result = kin_core.IkSolver(ARM).solve(kin_core.face_target([2, 0, 2], 1, EDGE), seed)
    assert result.success
    return result.q


START = grasp_m()
GOAL = START + np.array([np.pi / 2, 0, 0, 0, 0, 0, 0])
TOUCHED = [M, N]


def test_the_client_is_what_the_tests_think() -> None:
    scene = client()
    assert scene.first_collision(BASE, START, touched=[M]) is None
    assert scene.first_collision(BASE, GOAL, touched=[N]) is None
    assert ARM.forward(GOAL)[:3, 3] == pytest.approx([0, 0.6, 0.8], abs=1e-4)
    straight = kin_core.JointPathChecker(ARM).check(
        scene, BASE, np.array([START, GOAL]), touched=TOUCHED
    )
    assert straight.outcome == "collision" and straight.obstacle == "module 3"


def test_a_free_motion_is_the_straight_path() -> None:
    plan = kin_core.JointPathPlanner(ARM).plan(client(False), BASE, START, GOAL, touched=TOUCHED)
    assert plan.success and plan.strategy == "straight"
    assert plan.path.shape == (2, 7) and plan.iterations == 0
    assert plan.check.ok and plan.failure == ""


def test_the_planner_goes_round_a_module_that_blocks_the_straight_path() -> None:
    scene = client()
    plan = kin_core.JointPathPlanner(ARM).plan(scene, BASE, START, GOAL, touched=TOUCHED)
    assert plan.success, plan.failure
    assert plan.strategy == "sampled" and plan.iterations > 0
    assert (plan.path[0] == START).all() and (plan.path[-1] == GOAL).all()
    assert len(plan.path) >= 3
    again = kin_core.JointPathChecker(ARM).check(scene, BASE, plan.path, touched=TOUCHED)
    assert again.ok and again.samples == plan.check.samples


def test_the_same_seed_gives_the_same_path() -> None:
    scene = client()
    planner = kin_core.JointPathPlanner(ARM)
    first = planner.plan(scene, BASE, START, GOAL, touched=TOUCHED)
    again = planner.plan(scene, BASE, START, GOAL, touched=TOUCHED)
    fresh = kin_core.JointPathPlanner(ARM).plan(scene, BASE, START, GOAL, touched=TOUCHED)
    assert np.array_equal(first.path, again.path) and np.array_equal(first.path, fresh.path)
    options = kin_core.JointPathPlannerOptions()
    options.random_seed = 2
    other = kin_core.JointPathPlanner(ARM, options).plan(scene, BASE, START, GOAL, touched=TOUCHED)
    assert other.success
    assert not np.array_equal(other.path, first.path)


def test_retreat_and_approach_through_the_stow_configuration() -> None:
    scene = client(False)
    scene.add_box([0.4, 0.4, 0.7], [0.4, 0.4, 0.2], tag=B)  # low: the arm passes over it
    stow = np.zeros(7)  # straight up
    plan = kin_core.JointPathPlanner(ARM).plan(
        scene,
        BASE,
        START,
        GOAL,
        touched=TOUCHED,
        start_normal=[-1, 0, 0],
        goal_normal=[0, -1, 0],
        stow=stow,
    )
    assert plan.success and plan.strategy == "retreat_approach"
    # start, 10 waypoints 1 cm apart straight out of M's face, stow, 10 into N's, goal
    assert len(plan.path) == 23 and (plan.path[11] == stow).all()
    out = np.array([ARM.forward(q)[:3, 3] for q in plan.path[1:11]])
    assert out == pytest.approx(
        np.array([[0.6 - 0.01 * k, 0, 0.8] for k in range(1, 11)]), abs=1e-4
    )
    into = np.array([ARM.forward(q)[:3, 3] for q in plan.path[12:22]])
    assert into == pytest.approx(np.array([[0, 0.5 + 0.01 * k, 0.8] for k in range(10)]), abs=1e-4)


def test_a_grasped_module_is_carried_round_a_neighbour() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0.788, 0, 0.7105 - 0.35], [0.4, 0.4, 0.4], tag=9)
    start = np.array([-0.8, 0, 0, np.pi / 2, 0, 0, 0])
    goal = np.array([0.8, 0, 0, np.pi / 2, 0, 0, 0])
    pose = np.eye(4)
    pose[2, 3] = 0.2
    held = kin_core.GraspedModule(pose, [0.4, 0.4, 0.4], 3)
    planner = kin_core.JointPathPlanner(ARM)
    assert planner.plan(scene, BASE, start, goal).strategy == "straight"  # the arm alone
    plan = planner.plan(scene, BASE, start, goal, grasped=held)
    assert plan.success and plan.strategy == "sampled"
    checker = kin_core.JointPathChecker(ARM)
    assert checker.check(scene, BASE, plan.path, grasped=held).ok
    assert not checker.check(scene, BASE, np.array([start, goal]), grasped=held).ok


def test_failures_say_why() -> None:
    scene = client()
    planner = kin_core.JointPathPlanner(ARM)
    plan = planner.plan(scene, BASE, START, GOAL, touched=[M])  # the tool on N, not allowed
    assert not plan and plan.strategy == "none" and plan.path.shape[0] == 0
    assert plan.failure.startswith("goal: link interface-adapter hits module 2")
    options = kin_core.JointPathPlannerOptions()
    options.max_iterations = 1
    hurried = kin_core.JointPathPlanner(ARM, options)
    hurried_plan = hurried.plan(scene, BASE, START, GOAL, touched=TOUCHED)
    assert not hurried_plan.success
    assert hurried_plan.failure.startswith("straight: link ")
    assert "sampled: no path within 1 RRTConnect iterations" in hurried_plan.failure
    with pytest.raises(ValueError, match="normal"):
        planner.plan(scene, BASE, START, GOAL, start_normal=[0, 0, 0])
    with pytest.raises(ValueError, match="goal"):
        planner.plan(scene, BASE, START, np.zeros(6))
