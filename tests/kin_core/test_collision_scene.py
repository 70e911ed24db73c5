"""Collision scene from Python: known geometry, ignore tags, batch equals single."""

import numpy as np
import pytest

from oos import kin_core
from oos.data import ARMS

ARM = kin_core.load_arm(ARMS / "lwr4.yaml").model
UP = np.zeros(7)


def test_grasped_module_may_touch_the_tool_only() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0, 0, 1.2985 + 0.2], [0.4, 0.4, 0.4], tag=7)  # on the tool tip
    assert not scene.is_collision_free(np.eye(4), UP)
    assert scene.is_collision_free(np.eye(4), UP, ignore_tag=7)
    assert scene.distance(np.eye(4), UP) == 0.0


def test_distance_to_a_box_beside_the_arm() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0.5, 0, 0.5], [0.2, 0.2, 0.2], tag=1)
    assert scene.is_collision_free(np.eye(4), UP)
    assert scene.distance(np.eye(4), UP) == pytest.approx(0.4 + 0.001 - 0.065, abs=1e-5)


def test_batch_equals_single() -> None:
    scene = kin_core.CollisionScene(ARM)
    scene.add_box([0.45, 0, 0.6], [0.3, 0.3, 0.3], tag=1)
    rng = np.random.default_rng(3)
    qs = rng.uniform(ARM.lower, ARM.upper, size=(200, 7))
    free = scene.are_collision_free(np.eye(4), qs)
    assert 0 < free.sum() < 200
    assert [scene.is_collision_free(np.eye(4), q) for q in qs] == free.tolist()


def test_bad_input() -> None:
    scene = kin_core.CollisionScene(ARM)
    with pytest.raises(ValueError, match="positive"):
        scene.add_box([0, 0, 0], [0.1, -1, 0.1])
    with pytest.raises(ValueError, match="expected 7, got 3"):
        scene.is_collision_free(np.eye(4), np.zeros(3))
    with pytest.raises(ValueError, match="no such box"):
        scene.remove_box(99)
