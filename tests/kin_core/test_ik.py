"""IK from Python: round trips, limits, batch equals single, bad input raises cleanly."""

import numpy as np
import pytest
from numpy.typing import NDArray

from oos import kin_core
from oos.data import ARMS

ARM = kin_core.load_arm(ARMS / "lwr4.yaml").model


def _targets(n: int, seed: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    rng = np.random.default_rng(seed)
    q = rng.uniform(ARM.lower, ARM.upper, size=(n, ARM.dof))
    return q, np.stack([ARM.forward(x) for x in q])


def test_forward_hand_computed() -> None:
    t = ARM.forward(np.radians([0, 90, 0, 0, 0, 0, 0]))
    np.testing.assert_allclose(t[:3, 3], [-0.988, 0, 0.3105], atol=1e-12)


def test_round_trips_respect_limits() -> None:
    _, targets = _targets(200, 1)
    solver = kin_core.IkSolver(ARM)
    for t in targets:
        r = solver.solve(t, np.zeros(ARM.dof))
        assert r.success
        assert ARM.within_limits(r.q)
        np.testing.assert_allclose(ARM.forward(r.q), t, atol=1e-4)


def test_batch_equals_single_calls() -> None:
    _, targets = _targets(300, 2)
    solver = kin_core.IkSolver(ARM)
    q, ok = solver.solve_batch(targets, np.zeros(ARM.dof))
    assert q.shape == (300, ARM.dof)
    assert ok.dtype == np.bool_
    for i in range(0, 300, 7):
        r = solver.solve(targets[i], np.zeros(ARM.dof))
        assert r.success == ok[i]
        np.testing.assert_array_equal(r.q, q[i])


def test_unreachable_target_says_so() -> None:
    options = kin_core.IkOptions()
    options.max_restarts = 3
    far = np.eye(4)
    far[0, 3] = 3.0
    r = kin_core.IkSolver(ARM, options).solve(far, np.zeros(ARM.dof))
    assert not r
    assert r.attempts == 0  # the shoulder-wrist reach test answers before any IK


@pytest.mark.parametrize(
    ("target", "seed", "message"),
    [
        (np.full((4, 4), np.nan), np.zeros(7), "finite"),
        (np.eye(4), np.zeros(6), "expected 7, got 6"),
        (np.eye(4) * 2, np.zeros(7), "rotation"),
    ],
)
def test_bad_single_input_raises(
    target: NDArray[np.float64], seed: NDArray[np.float64], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        kin_core.IkSolver(ARM).solve(target, seed)


@pytest.mark.parametrize(
    ("targets", "seeds", "message"),
    [
        # the right ndim, a wrong shape: the shape it got, no ndim
        (np.zeros((3, 3, 3)), np.zeros(7), "targets: expected shape (N, 4, 4), got (3, 3, 3)"),
        (np.zeros((2, 4, 3)), np.zeros(7), "targets: expected shape (N, 4, 4), got (2, 4, 3)"),
        # a wrong ndim: that, and the shape
        (np.eye(4), np.zeros(7), "targets: expected shape (N, 4, 4), got ndim 2, shape (4, 4)"),
        (
            np.stack([np.eye(4)] * 2),
            np.zeros((2, 7, 1)),
            "seeds: expected shape (dof,) or (N, dof), got ndim 3, shape (2, 7, 1)",
        ),
    ],
)
def test_batch_shape_errors_name_expected_and_actual_shape(
    targets: NDArray[np.float64], seeds: NDArray[np.float64], message: str
) -> None:
    with pytest.raises(kin_core.InputError) as raised:
        kin_core.IkSolver(ARM).solve_batch(targets, seeds)
    assert str(raised.value) == message


def test_bad_batch_shapes_raise() -> None:
    solver = kin_core.IkSolver(ARM)
    with pytest.raises(ValueError, match="expected 1 or 2"):
        solver.solve_batch(np.stack([np.eye(4)] * 2), np.zeros((3, 7)))
    nan_pose = np.stack([np.eye(4)] * 2)
    nan_pose[1, 0, 3] = np.nan
    with pytest.raises(ValueError, match=r"targets\[1\]"):
        solver.solve_batch(nan_pose, np.zeros(7))


def test_solve_in_scene_goes_past_colliding_solutions() -> None:
    """A target with a box where the seed's elbow would be: the answer must avoid the box."""
    solver = kin_core.IkSolver(ARM)
    q0 = np.radians([0, 60, 0, -60, 0, 30, 0])
    target = ARM.forward(q0)
    scene = kin_core.CollisionScene(ARM)
    free = solver.solve_in_scene(target, q0, scene, np.eye(4))
    np.testing.assert_allclose(free.q, q0, atol=1e-6)  # empty scene: the seed itself
    elbow = ARM.capsules(q0)[1][1]  # end of the upper arm
    scene.add_box(elbow, [0.1, 0.1, 0.1], tag=1)
    assert not scene.is_collision_free(np.eye(4), q0)
    r = solver.solve_in_scene(target, q0, scene, np.eye(4))
    assert r.success and r.attempts > 1
    assert scene.is_collision_free(np.eye(4), r.q)
    np.testing.assert_allclose(ARM.forward(r.q), target, atol=1e-4)
