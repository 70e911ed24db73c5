"""The joint path check from Python: free and colliding sweeps of known geometry, the grasped
module, the tool's tip on a touched module, the sampling bound, batch equals single."""

import numpy as np
import pytest
from numpy.typing import NDArray

from oos import kin_core
from oos.data import ARMS

ARM = kin_core.load_arm(ARMS / "lwr4.yaml").model
BASE = np.eye(4)


def horizontal(yaw: float) -> NDArray[np.float64]:
    """The forearm horizontal along +x (a3 at 90 deg), turned by `yaw` about the base's z axis:
    the gripper point at radius 0.588 m, height 0.7105 m, pointing outwards."""
    q = np.zeros(7)
    q[0] = yaw
    q[3] = np.pi / 2
    return q


SWEEP = np.array([horizontal(-0.8), horizontal(0.8)])


def module_on_gripper(tag: int) -> kin_core.GraspedModule:
    """A 0.4 m module held square on the gripper, its face centre on the gripper point."""
    pose = np.eye(4)
    pose[2, 3] = 0.2
    return kin_core.GraspedModule(pose, [0.4, 0.4, 0.4], tag)


def test_a_free_sweep_passes() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([-1.5, 0, 0.5], [0.4, 0.4, 0.4], tag=7)  # behind the arm
    checker = kin_core.JointPathChecker(ARM)
    result = checker.check(scene, BASE, SWEEP)
    assert result.ok and result.outcome == "free" and result.collision is None
    times = checker.sample_times(SWEEP[0], SWEEP[1])
    assert result.samples == 1 + len(times) == len(checker.samples(SWEEP))
    assert times == sorted(times) and times[-1] == 1.0
    # The gripper point travels 1.6 rad at 0.588 m from the first joint's axis: at least
    # that over 1 cm samples; the tool's far side (0.05 m more) bounds it, plus one per chunk.
    assert 1.6 * 0.588 / 0.01 <= len(times) <= 1.6 * 0.638 / 0.01 + 30


def test_a_sweep_through_a_module_names_the_link_and_the_module() -> None:
    scene = kin_core.CollisionScene(ARM)
    box = scene.add_box([0.2, 0, 0.7105], [0.1, 0.1, 0.1], tag=7)  # on the forearm at yaw 0
    result = kin_core.JointPathChecker(ARM).check(scene, BASE, SWEEP)
    assert not result and result.outcome == "collision"
    assert result.part == "link a4"  # the forearm of lwr4.yaml
    assert result.obstacle == "module 7"
    assert result.collision is not None
    assert (result.collision.tag, result.collision.box_id) == (7, box)
    assert result.segment == 0 and 0.0 < result.fraction < 0.5
    assert result.description.startswith("link a4 hits module 7 on segment 0 at ")
    assert result.q is not None
    assert not scene.is_collision_free(BASE, result.q)


def test_a_grasped_module_sweeping_through_a_neighbour_is_named() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0.788, 0, 0.7105 - 0.35], [0.4, 0.4, 0.4], tag=9)  # below the held module
    checker = kin_core.JointPathChecker(ARM)
    assert checker.check(scene, BASE, SWEEP).ok  # the arm alone passes
    result = checker.check(scene, BASE, SWEEP, grasped=module_on_gripper(3))
    assert result.outcome == "collision"
    assert result.part == "grasped module 3"
    assert result.obstacle == "module 9"
    assert result.collision is not None and result.collision.part == -1


def test_held_at_keeps_the_module_where_the_gripper_took_it() -> None:
    q = horizontal(0.3)
    centre = ARM.forward(q)[:3, :3] @ [0, 0, 0.2] + ARM.forward(q)[:3, 3]
    held = kin_core.GraspedModule.held_at(ARM, BASE, q, centre, [0.4, 0.4, 0.4], 3)
    assert held.pose_in_tool[:3, 3] == pytest.approx([0, 0, 0.2], abs=1e-12)
    scene = kin_core.CollisionScene(ARM)
    assert scene.first_collision(BASE, q, grasped=held) is None


def test_the_tool_tip_may_enter_a_touched_module_only() -> None:
    scene = kin_core.CollisionScene(ARM)
    up = np.zeros(7)  # the gripper point at z = 1.2985
    scene.add_box([0, 0, 1.2985 + 0.2], [0.4, 0.4, 0.4], tag=3)  # its face on the gripper point
    assert scene.first_collision(BASE, up, touched=[3]) is None
    hit = scene.first_collision(BASE, up)
    assert hit is not None and hit.tag == 3 and hit.obstacle == "box"
    result = kin_core.JointPathChecker(ARM).check(scene, BASE, np.array([up]))
    assert result.part == "link interface-adapter"


def test_a_waypoint_beyond_its_limits_is_named() -> None:
    bad = horizontal(0)
    bad[1] = 2.5  # a2 stops at 120 deg
    result = kin_core.JointPathChecker(ARM).check(
        kin_core.CollisionScene(ARM), BASE, np.array([horizontal(0), bad])
    )
    assert result.outcome == "joint_limit"
    assert (result.segment, result.joint, result.part) == (1, 1, "joint a2")


@pytest.mark.parametrize("max_step", [0.01, 0.03])
def test_the_tool_point_moves_at_most_max_step_between_samples(max_step: float) -> None:
    """Between two samples, the gripper point and every corner of the held module travel
    no more than max_step (measured along a finer walk between them)."""
    checker = kin_core.JointPathChecker(ARM, max_step)
    held = module_on_gripper(1)
    rng = np.random.default_rng(4)
    # The gripper point and the held module's corners, gripper frame (homogeneous columns).
    points = np.array(
        [[0, 0, 0, 1]] + [[x, y, z, 1] for x in (-0.2, 0.2) for y in (-0.2, 0.2) for z in (0, 0.4)]
    ).T
    walk = np.linspace(0, 1, 5)
    for _ in range(5):
        path = rng.uniform(ARM.lower, ARM.upper, size=(3, 7))
        samples = checker.samples(path, held)
        assert (samples[0] == path[0]).all() and (samples[-1] == path[-1]).all()
        a, b = samples[:-1, None, :], samples[1:, None, :]
        fine = a + (b - a) * walk[None, :, None]  # (S - 1, 5, 7)
        at = np.array([[(ARM.forward(q) @ points)[:3] for q in row] for row in fine])
        travel = np.linalg.norm(np.diff(at, axis=1), axis=2).sum(axis=1)  # (S - 1, points)
        assert travel.max() <= max_step
        assert travel[:, 0].max() > max_step / 10  # and the samples are not absurdly dense


def test_batch_equals_single() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0.45, 0.1, 0.6], [0.3, 0.3, 0.3], tag=1)
    checker = kin_core.JointPathChecker(ARM)
    rng = np.random.default_rng(8)
    paths = [rng.uniform(ARM.lower, ARM.upper, size=(2, 7)) for _ in range(20)]
    batch = checker.check_batch(scene, BASE, paths, threads=2)
    single = [checker.check(scene, BASE, p) for p in paths]
    assert [r.description for r in batch] == [r.description for r in single]
    assert 0 < sum(r.ok for r in batch) < len(paths)


def test_module_boxes_carry_the_module_ids() -> None:
    occupancy = kin_core.CellOccupancy()
    occupancy.occupy([2, 0, 1], 6, 1 << 4)  # a payload facing +z
    occupancy.occupy([3, 0, 1], 5)
    scene = kin_core.CollisionScene(ARM)
    rows = kin_core.add_module_boxes(scene, occupancy, [1, 0, 0], 0.4)
    assert [(m, f) for _, m, f in rows] == [(6, -1), (6, 4), (5, -1)]
    assert [scene.tag(b) for b, _, _ in rows] == [6, 6, 5]
    held_left_out = kin_core.add_module_boxes(
        kin_core.CollisionScene(ARM), occupancy, [1, 0, 0], 0.4, exclude=6
    )
    assert len(held_left_out) == 1


def test_bad_input() -> None:
    checker = kin_core.JointPathChecker(ARM)
    scene = kin_core.CollisionScene(ARM)
    with pytest.raises(ValueError, match="expected 7, got 6"):
        checker.check(scene, BASE, np.zeros((2, 6)))
    with pytest.raises(ValueError, match="at least one waypoint"):
        checker.check(scene, BASE, np.zeros((0, 7)))
    with pytest.raises(ValueError, match="finite"):
        checker.check(scene, BASE, np.full((2, 7), np.nan))
    with pytest.raises(ValueError, match="positive"):
        kin_core.JointPathChecker(ARM, 0.0)
    with pytest.raises(ValueError, match="size"):
        kin_core.GraspedModule(np.eye(4), [0.4, 0, 0.4])
