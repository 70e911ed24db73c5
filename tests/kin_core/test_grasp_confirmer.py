"""GraspConfirmer: the workspace model's answer confirmed in a scene (IK + collision)."""

from __future__ import annotations

import numpy as np
import pytest

from oos import kin_core
from oos.data import ARMS
from oos.kin_core import workspace

LWR = kin_core.load_arm(ARMS / "lwr4.yaml")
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


def _cluttered(rng: np.random.Generator, cell: tuple[int, int, int]) -> kin_core.CellOccupancy:
    """Module 0 at `cell` and up to 24 others within two cells of it, a tenth of them with
    payloads."""
    occupancy = kin_core.CellOccupancy()
    occupancy.occupy(cell, 0, 0)
    for i in range(1, 25):
        c = tuple(int(v) for v in np.add(cell, rng.integers(-2, 3, size=3)))
        if c != cell:
            occupancy.occupy(c, i, int(rng.integers(64)) if rng.random() < 0.1 else 0)
    return occupancy


def test_confirmed_joints_reach_the_face_clear_of_the_scene(
    model: kin_core.WorkspaceModel,
) -> None:
    """Every configuration confirm_near gives in a cluttered scene (the model's own, one with
    its elbow turned, or an IK restart's) puts the gripper on the face and is clear of the
    scene's boxes, as forward kinematics and a CollisionScene built here find."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    rng = np.random.default_rng(11)
    edge = model.edge
    confirmed = turned = 0
    for kind in (0, 21, 42, 63):
        targets = _reachable(model, kind)
        base = (2, -1, 1)
        frame = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, edge))
        for _ in range(40):
            rel, face = targets[int(rng.integers(len(targets)))]
            cell = (base[0] + rel[0], base[1] + rel[1], base[2] + rel[2])
            occupancy = _cluttered(rng, cell)
            q = confirmer.confirm_near(occupancy, kind, base, cell, face)
            if q is None:
                continue
            confirmed += 1
            seed = model.seed_joints(kind, rel, face)
            assert seed is not None
            # A turn of the elbow keeps the elbow joint to the bit; IK from elsewhere does not.
            turned += bool(q[3] == seed[3] and not np.allclose(q, seed))
            reached = frame @ LWR.model.forward(q)
            want = np.asarray(kin_core.face_target(rel, face, edge))
            np.testing.assert_allclose(reached[:3, 3], want[:3, 3], atol=1e-4)
            np.testing.assert_allclose(reached[:3, 2], want[:3, 2], atol=1e-3)
            scene = kin_core.CollisionScene(LWR.model)
            for x, y, z, tag in confirmer.scene_near(occupancy, base, cell):
                scene.add_box((edge * x, edge * y, edge * z), (edge, edge, edge), tag)
            assert scene.is_collision_free(frame, q, 1)
    assert confirmed > 20 and turned > 0


def test_a_blocked_tool_is_refused_from_every_pose(model: kin_core.WorkspaceModel) -> None:
    """tool_blocked says yes only where confirm_near says no from every pose tried (the
    tool's place is fixed by the target), and it says both in cluttered scenes."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    rng = np.random.default_rng(7)
    said = {True: 0, False: 0}
    confirmed = 0
    for kind in (0, 21, 42, 63):
        targets = _reachable(model, kind)
        base = (2, -1, 1)
        for n in range(40):
            rel, face = targets[int(rng.integers(len(targets)))]
            cell = (base[0] + rel[0], base[1] + rel[1], base[2] + rel[2])
            occupancy = _cluttered(rng, cell)
            exclude = 0 if n % 4 == 0 else -1  # sometimes the grasped module is carried
            blocked = confirmer.tool_blocked(occupancy, cell, face, exclude)
            said[blocked] += 1
            q = confirmer.confirm_near(occupancy, kind, base, cell, face, exclude)
            if blocked:
                assert q is None, (kind, cell, face)
            confirmed += q is not None
    assert said[True] > 10 and said[False] > 10 and confirmed > 0


def test_tool_blocked_by_a_module_or_a_payload_in_front(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    occupancy = kin_core.CellOccupancy()
    occupancy.occupy((0, 0, 0), 0, 0)
    assert not confirmer.tool_blocked(occupancy, (0, 0, 0), 4)
    occupancy.occupy((0, 0, 1), 1, 0)  # in front of face +z
    assert confirmer.tool_blocked(occupancy, (0, 0, 0), 4)
    assert not confirmer.tool_blocked(occupancy, (0, 0, 0), 5)
    assert not confirmer.tool_blocked(occupancy, (0, 0, 0), 4, exclude=1)  # carried away
    occupancy.vacate((0, 0, 1))
    occupancy.occupy((1, 0, 1), 2, 0b000010)  # a payload facing -x keeps (0, 0, 1) clear
    assert confirmer.tool_blocked(occupancy, (0, 0, 0), 4)
    occupancy.occupy((1, 0, 1), 2, 0b000001)  # now facing +x, away from the tool
    assert not confirmer.tool_blocked(occupancy, (0, 0, 0), 4)
    with pytest.raises(kin_core.InputError, match="face"):
        confirmer.tool_blocked(occupancy, (0, 0, 0), 6)


def _with_roll_of(target: np.ndarray, reached: np.ndarray) -> np.ndarray:
    """`target` turned about its z axis so that its x axis matches `reached`'s (as the
    confirmer keeps the roll of the model's configuration)."""
    x = reached[:3, 0]
    roll = np.arctan2(x @ target[:3, 1], x @ target[:3, 0])
    c, s = np.cos(roll), np.sin(roll)
    turn = np.eye(4)
    turn[:2, :2] = [[c, -s], [s, c]]
    return target @ turn


def test_a_walled_in_tool_is_refused_as_ik_in_the_scene_refuses_it(
    model: kin_core.WorkspaceModel,
) -> None:
    """The confirmer says no without a scene or IK when the tool's capsule lies deep in a box;
    every answer is still the one of IK + collision in the same scene (solve_in_scene): a
    module in each cell around the one in front of the face."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    solver = kin_core.IkSolver(LWR.model)
    edge = model.edge
    answers = {True: 0, False: 0}
    for kind in (0, 37):
        base = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, edge))
        for cell, face in _reachable(model, kind)[:4]:
            v = FACE_VECTORS[face]
            seed = model.seed_joints(kind, cell, face)
            assert seed is not None
            target = np.linalg.inv(base) @ np.asarray(kin_core.face_target(cell, face, edge))
            target = _with_roll_of(target, np.asarray(LWR.model.forward(seed)))
            for d in np.ndindex(3, 3, 3):
                blocker = tuple(int(cell[i] + v[i] + d[i] - 1) for i in range(3))
                if blocker == tuple(cell):
                    continue
                got = confirmer.confirm(kind, cell, face, [(*cell, 1), (*blocker, 0)], 1)
                scene = kin_core.CollisionScene(LWR.model)
                scene.add_box(edge * np.asarray(cell), (edge,) * 3, 1)
                scene.add_box(edge * np.asarray(blocker), (edge,) * 3, 0)
                want = solver.solve_in_scene(target, seed, scene, base, 1)
                assert (got is not None) == want.success, (kind, cell, face, blocker)
                answers[want.success] += 1
    assert answers[True] > 0 and answers[False] > 0  # both kinds of answer were asked


def test_cluttered_targets_are_answered_as_ik_in_the_scene_answers_them(
    model: kin_core.WorkspaceModel,
) -> None:
    """The confirmer asks its proofs (walled-in tool, elbow swivel) before it fills the scene
    and runs IK; with modules all round the target its answers are still those of IK +
    collision in the same scene, where the swivel proof comes only after the seed's attempt."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    solver = kin_core.IkSolver(LWR.model)
    edge = model.edge
    rng = np.random.default_rng(11)
    answers = {True: 0, False: 0}
    for kind in (0, 37):
        base = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, edge))
        for cell, face in _reachable(model, kind)[:4]:
            seed = model.seed_joints(kind, cell, face)
            assert seed is not None
            target = np.linalg.inv(base) @ np.asarray(kin_core.face_target(cell, face, edge))
            target = _with_roll_of(target, np.asarray(LWR.model.forward(seed)))
            front = tuple(int(cell[i] + FACE_VECTORS[face][i]) for i in range(3))
            for _ in range(8):
                blockers = {
                    tuple(int(front[i] + rng.integers(-2, 3)) for i in range(3)) for _ in range(8)
                } - {tuple(cell), front}
                got = confirmer.confirm(
                    kind, cell, face, [(*cell, 1)] + [(*b, 0) for b in sorted(blockers)], 1
                )
                scene = kin_core.CollisionScene(LWR.model)
                scene.add_box(edge * np.asarray(cell), (edge,) * 3, 1)
                for b in sorted(blockers):
                    scene.add_box(edge * np.asarray(b), (edge,) * 3, 0)
                want = solver.solve_in_scene(target, seed, scene, base, 1)
                assert (got is not None) == want.success, (kind, cell, face, sorted(blockers))
                answers[want.success] += 1
    assert answers[True] > 0 and answers[False] > 0  # both kinds of answer were asked


def test_bad_input_is_a_clear_error(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    with pytest.raises(TypeError, match="confirm"):  # rows of three, not (x, y, z, tag)
        confirmer.confirm(0, (1, 0, 0), 0, [(1, 0, 0)], 1)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="kind"):
        confirmer.confirm(64, (1, 0, 0), 0, [], 1)


def _scene_by_hand(
    occupied: dict[tuple[int, int, int], tuple[int, int]],
    base: tuple[int, int, int],
    target: tuple[int, int, int],
    exclude: int,
    radius: float,
) -> list[tuple[int, int, int, int]]:
    """What GraspConfirmer.scene_near should give, written out plainly."""
    rows: list[tuple[int, int, int, int]] = []
    taken = False
    for cell in sorted(occupied):
        module, payloads = occupied[cell]
        d = tuple(c - b for c, b in zip(cell, base, strict=True))
        if module == exclude or sum(x * x for x in d) > radius * radius:
            continue
        grasped = cell == target
        taken = taken or grasped
        rows.append((d[0], d[1], d[2], 1 if grasped else 0))
        for w, v in enumerate(FACE_VECTORS):
            if payloads >> w & 1:
                rows.append((d[0] + v[0], d[1] + v[1], d[2] + v[2], kin_core.NO_TAG))
    if not taken:
        rows.append((*(t - b for t, b in zip(target, base, strict=True)), 1))  # type: ignore[arg-type]
    return rows


def test_scene_near_is_the_modules_within_reach_of_the_base(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    radius = LWR.model.reach / model.edge + np.sqrt(3) / 2 + 0.5
    rng = np.random.default_rng(3)
    for _ in range(50):
        occupancy = kin_core.CellOccupancy()
        occupied: dict[tuple[int, int, int], tuple[int, int]] = {}
        for i in range(60):
            cell = tuple(int(v) for v in rng.integers(-8, 9, size=3))
            payloads = int(rng.integers(0, 64)) if rng.random() < 0.3 else 0
            occupancy.occupy(cell, i, payloads)
            occupied[cell] = (i, payloads)  # type: ignore[index]
        base = tuple(int(v) for v in rng.integers(-4, 5, size=3))
        cells = sorted(occupied)
        target = cells[int(rng.integers(len(cells)))] if rng.random() < 0.5 else (20, 0, 0)
        exclude = int(rng.integers(-1, 60))
        want = _scene_by_hand(occupied, base, target, exclude, radius)  # type: ignore[arg-type]
        assert confirmer.scene_near(occupancy, base, target, exclude) == [list(r) for r in want]


def test_confirm_near_is_confirm_in_that_scene_and_keeps_its_answers(
    model: kin_core.WorkspaceModel,
) -> None:
    near = kin_core.GraspConfirmer(LWR.model, model)
    plain = kin_core.GraspConfirmer(LWR.model, model)
    occupancy = kin_core.CellOccupancy()
    for i in range(10):  # a stack along x, the module at x = 4 with a payload facing +y
        occupancy.occupy((i, 0, 0), i, 0b000100 if i == 4 else 0)
    base = (5, -2, -2)
    answers = []
    for cell, face in [((9, 0, 0), 0), ((4, 0, 0), 4), ((6, 0, 0), 3), ((5, 1, 0), 4)]:
        for kind in (0, 7, 56):
            got = near.confirm_near(occupancy, kind, base, cell, face)
            d = tuple(c - b for c, b in zip(cell, base, strict=True))
            want = plain.confirm(kind, d, face, near.scene_near(occupancy, base, cell), 1)
            assert (got is None) == (want is None)
            if got is not None and want is not None:
                np.testing.assert_array_equal(got, want)
            answers.append(got)
    assert any(a is not None for a in answers) and any(a is None for a in answers)
    # Shifted by whole cells, the same problems: the same answers.
    shifted = kin_core.CellOccupancy()
    for i in range(10):
        shifted.occupy((i + 3, 1, -2), i, 0b000100 if i == 4 else 0)
    again = []
    for cell, face in [((9, 0, 0), 0), ((4, 0, 0), 4), ((6, 0, 0), 3), ((5, 1, 0), 4)]:
        for kind in (0, 7, 56):
            moved = (cell[0] + 3, cell[1] + 1, cell[2] - 2)
            again.append(near.confirm_near(shifted, kind, (8, -1, -4), moved, face))
    for a, b in zip(answers, again, strict=True):
        assert (a is None) == (b is None)
        if a is not None and b is not None:
            np.testing.assert_array_equal(a, b)


def test_cell_occupancy_bad_input_is_a_clear_error(model: kin_core.WorkspaceModel) -> None:
    occupancy = kin_core.CellOccupancy()
    with pytest.raises(kin_core.InputError, match="payloads"):
        occupancy.occupy((0, 0, 0), 1, 64)
    with pytest.raises(kin_core.InputError, match="module id"):
        occupancy.occupy((0, 0, 0), -2)
    assert len(occupancy) == 0 and occupancy.at((0, 0, 0)) is None
    occupancy.occupy_all([[1, 2, 3], [4, 5, 6]], [0, 1], [0, 3])
    assert occupancy.at((4, 5, 6)) == (1, 3) and len(occupancy) == 2
    with pytest.raises(kin_core.InputError, match="payloads"):  # all or nothing
        occupancy.occupy_all([[7, 7, 7], [8, 8, 8]], [2, 3], [0, 99])
    expected = "occupy_all: expected integer arrays cells (N, 3), ids (N,) and payloads (N,), got "
    with pytest.raises(kin_core.InputError) as raised:
        occupancy.occupy_all([[7, 7, 7]], [2, 3], [0, 0])
    assert str(raised.value) == expected + "shapes (1, 3), (2,) and (2,)"
    with pytest.raises(kin_core.InputError) as raised:
        occupancy.occupy_all([[7, 7]], [2], [0])
    assert str(raised.value) == expected + "shapes (1, 2), (1,) and (1,)"
    with pytest.raises(kin_core.InputError) as raised:  # not truncated
        occupancy.occupy_all(np.array([[7.5, 7, 7]]), np.array([2]), np.array([0], dtype=np.int32))
    assert str(raised.value) == expected + f"float64, {np.array([2]).dtype} and int32"
    with pytest.raises(kin_core.InputError, match=r"cells\[1\]: coordinates"):
        occupancy.occupy_all([[7, 7, 7], [2**40, 0, 0]], [2, 3], [0, 0])
    assert len(occupancy) == 2 and occupancy.at((7, 7, 7)) is None
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    with pytest.raises(kin_core.InputError, match="base_cell"):
        confirmer.confirm_near(occupancy, 0, (2**31 - 1, 0, 0), (0, 0, 0), 0)


def test_the_servicer_body_fits_unless_a_module_overlaps_it(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    body = LWR.model.description.servicer_body
    for kind in (0, 13, 63):
        cells = confirmer.body_cells(kind)
        assert cells == sorted(cells) and len(cells) >= 1
        occupancy = kin_core.CellOccupancy()
        base = (3, -1, 2)
        assert confirmer.body_fits(occupancy, kind, base)
        # A module in every cell next to the body's cells, none in them: it still fits.
        inside = {tuple(c) for c in cells}
        for i, (x, y, z) in enumerate(cells):
            for v in FACE_VECTORS:
                n = (x + v[0], y + v[1], z + v[2])
                if n not in inside:
                    occupancy.occupy(tuple(b + c for b, c in zip(base, n, strict=True)), i)
        assert confirmer.body_fits(occupancy, kind, base)
        # A module where the body's centre is: it does not.
        t = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, model.edge))
        centre = t[:3, :3] @ np.asarray(body.center) + t[:3, 3]
        cell = tuple(int(np.floor(v / model.edge + 0.5)) for v in centre)
        assert cell in inside
        occupancy.occupy(tuple(b + c for b, c in zip(base, cell, strict=True)), 99)
        assert not confirmer.body_fits(occupancy, kind, base)


def test_body_cells_hold_every_cube_the_body_overlaps(model: kin_core.WorkspaceModel) -> None:
    """For every pose kind: a cube FCL finds overlapping the body box is one of its
    body_cells (never too few); a module in any of them, and only there, makes the body
    not fit; a grid-aligned body's cells are exactly the cubes FCL finds (a cube the body is
    flush with is not one)."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    edge = model.edge
    near = [(i, j, k) for i in range(-3, 4) for j in range(-3, 4) for k in range(-3, 4)]
    for kind in range(kin_core.POSE_KINDS):
        base = np.asarray(kin_core.base_transform((0, 0, 0), kind // 8, kind % 8, edge))
        cells = {tuple(c) for c in confirmer.body_cells(kind)}
        for cell in near:
            scene = kin_core.CollisionScene(LWR.model)
            scene.add_box([edge * v for v in cell], [edge] * 3, 0)
            overlaps = scene.body_collides(base)
            assert not overlaps or cell in cells, (kind, cell)
            if kind % 2 == 0:  # a grid-aligned body (even orientations): its box is its bounds
                assert overlaps == (cell in cells), (kind, cell)
            occupancy = kin_core.CellOccupancy()
            occupancy.occupy(cell, 0)
            assert confirmer.body_fits(occupancy, kind, (0, 0, 0)) == (cell not in cells)
    # A pose of the reversed stacks whose body is flush under the cube above it.
    cells = {tuple(c) for c in confirmer.body_cells(8 * 7)}  # offset (1, 1, 1), not turned
    assert (0, 1, 1) not in cells and (0, 1, 0) in cells


def test_reach_cells_covers_the_scene_and_the_body(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    body = max(abs(v) for kind in range(64) for c in confirmer.body_cells(kind) for v in c)
    assert confirmer.reach_cells == max(int(np.ceil(confirmer.near_cells)), body)


def test_body_fits_rows_is_body_fits_per_row(model: kin_core.WorkspaceModel) -> None:
    """The batch over a workspace answer's rows (relative to an origin) says what body_fits
    says of each pose, for int32 rows read in place and for other integer types alike."""
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    rng = np.random.default_rng(3)
    occupancy = kin_core.CellOccupancy()
    for i, cell in enumerate(rng.integers(-4, 5, size=(200, 3))):
        occupancy.occupy(tuple(cell.tolist()), i)
    rows = model.poses_reaching_all([((0, 0, 0), 4)])[0]
    origin = (1, -2, 0)
    fits = confirmer.body_fits_rows(occupancy, rows, origin)
    assert fits.dtype == np.bool_ and fits.shape == (len(rows),)
    want = [
        confirmer.body_fits(occupancy, 8 * o + n, (x + origin[0], y + origin[1], z + origin[2]))
        for x, y, z, o, n in rows.tolist()
    ]
    assert fits.tolist() == want and 0 < sum(want) < len(want)
    wide = confirmer.body_fits_rows(occupancy, rows.astype(np.int64), origin)
    np.testing.assert_array_equal(wide, fits)
    backwards = confirmer.body_fits_rows(occupancy, rows[::-1], origin)  # not in C order
    np.testing.assert_array_equal(backwards, fits[::-1])
    empty = confirmer.body_fits_rows(occupancy, np.zeros((0, 5), dtype=np.int32), origin)
    assert empty.shape == (0,)


def test_body_fits_rows_names_bad_rows(model: kin_core.WorkspaceModel) -> None:
    confirmer = kin_core.GraspConfirmer(LWR.model, model)
    occupancy = kin_core.CellOccupancy()
    with pytest.raises(kin_core.InputError, match=r"rows\[1\]: servicer pose offset"):
        confirmer.body_fits_rows(occupancy, np.array([[0, 0, 0, 0, 0], [0, 0, 0, 8, 0]]), (0, 0, 0))
    with pytest.raises(kin_core.InputError, match=r"rows\[0\]: values beyond the int range"):
        confirmer.body_fits_rows(occupancy, np.array([[2**40, 0, 0, 0, 0]]), (0, 0, 0))
    with pytest.raises(kin_core.InputError, match=r"expected shape \(N, 5\)"):
        confirmer.body_fits_rows(occupancy, np.zeros((3, 4), dtype=np.int32), (0, 0, 0))
    with pytest.raises(kin_core.InputError, match="integer array"):
        confirmer.body_fits_rows(occupancy, np.zeros((3, 5)), (0, 0, 0))
