"""GraspConfirmer: the workspace model's answer confirmed in a scene (IK + collision)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import kin_core
from kin_core import workspace

LWR = kin_core.load_arm(Path(__file__).resolve().parents[2] / "data" / "arms" / "lwr4.yaml")
FACE_VECTORS = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> kin_core.WorkspaceModel:
    built, _ = workspace.load_or_build(LWR, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return built


def _reachable(model: kin_core.WorkspaceModel, kind: int) -> list[tuple[tuple[int, int, int], int]]:
    """(cell, face) targets the model says pose kind `kind` at cell 0 reaches, best first."""
    found = model.faces_reachable((0, 0, 0), kind // 8, kind % 8)
    return [(cell, face) for cell, face, _ in sorted(found, key=lambda r: -r[2])]


@pytest.mark.parametrize("kind", [0, 9, 37])
def test_confirms_free_targets_with_joints_that_reach_them(
    model: kin_core.WorkspaceModel, kind: int
) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    base = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, model.edge))
    for cell, face in _reachable(model, kind)[:20]:
        q = confirmer.confirm(kind, cell, face, [(*cell, 1)], 1)
        assert q is not None
        reached = base @ LWR.model.forward(q)
        want = np.asarray(kin_core.face_target(cell, face, model.edge))
        np.testing.assert_allclose(reached[:3, 3], want[:3, 3], atol=1e-4)
        np.testing.assert_allclose(reached[:3, 2], want[:3, 2], atol=1e-3)  # approach axis


def test_a_module_in_front_of_the_face_blocks_it(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    cell, face = _reachable(model, 0)[0]
    v = FACE_VECTORS[face]
    front = (cell[0] + v[0], cell[1] + v[1], cell[2] + v[2])
    free = [(*cell, 1)]
    blocked = [(*cell, 1), (*front, 0)]
    assert confirmer.confirm(0, cell, face, free, 1) is not None
    assert confirmer.confirm(0, cell, face, blocked, 1) is None
    # Untagged, the grasped module itself is an obstacle for the tool.
    assert confirmer.confirm(0, cell, face, free, kin_core.NO_TAG) is None


def test_bad_input_is_a_clear_error(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    with pytest.raises(TypeError, match="confirm"):  # rows of three, not (x, y, z, tag)
        confirmer.confirm(0, (1, 0, 0), 0, [(1, 0, 0)], 1)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="kind"):
        confirmer.confirm(64, (1, 0, 0), 0, [], 1)
