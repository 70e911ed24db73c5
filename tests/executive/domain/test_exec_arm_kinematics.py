"""ArmKinematics: the workspace model proposes, IK + FCL collision in the real scene confirm."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from exec_helpers import arm_validator_kinematics

from oos import kin_core
from oos.data import ARMS, SCENARIOS
from oos.executive.domain import plan_goals
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.scenario import parse_scenario, stack_scenario
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.geometry import FACE_VECTORS, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, ModuleSpec, WorldState
from oos.kin_core import workspace
from oos.sim.oracle import servicer_body_cells, validate_plan

ARM = kin_core.load_arm(ARMS / "lwr4.yaml")


@pytest.fixture(scope="module")
def kin(tmp_path_factory: pytest.TempPathFactory) -> ArmKinematics:
    model, _ = workspace.load_or_build(ARM, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return ArmKinematics(ARM, model)


def _target_in_base(pose: ServicerPose, cell: tuple[int, int, int], face: int) -> np.ndarray:
    base = kin_core.base_transform(
        pose.cell, workspace.offset_index(pose.offset), pose.orientation, 0.4
    )
    return np.linalg.solve(base, kin_core.face_target(cell, face, 0.4))


def test_confirmed_joints_grasp_the_face(kin: ArmKinematics) -> None:
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    cell, face = state.cell_of["M9"], 3  # the -y face of the end module
    poses = kin.poses_reaching([(cell, face)])
    assert len(poses) > 10
    confirmed = 0
    for pose in list(poses[:8]):
        assert kin.reaches(pose, cell, face)
        joints = kin.confirm(state, pose, cell, face, None)
        if joints is None:
            continue
        confirmed += 1
        reached = ARM.model.forward(np.array(joints))
        want = _target_in_base(pose, cell, face)
        np.testing.assert_allclose(reached[:3, 3], want[:3, 3], atol=1e-4)
        np.testing.assert_allclose(reached[:3, 2], want[:3, 2], atol=1e-3)  # z into the module
    assert confirmed > 0


def test_a_module_where_the_arm_was_is_avoided(kin: ArmKinematics) -> None:
    """Put a module where the elbow of the confirmed configuration was: the next answer is
    None or a configuration that the real scene shows collision-free."""
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    cell, face = state.cell_of["M9"], 3
    pose, joints = next((p, j) for p in kin.poses_reaching([(cell, face)])
                        if (j := kin.confirm(state, p, cell, face, None)) is not None)  # fmt: skip
    base = kin_core.base_transform(
        pose.cell, workspace.offset_index(pose.offset), pose.orientation, 0.4
    )
    elbow = base[:3, :3] @ ARM.model.capsules(np.array(joints))[1][1] + base[:3, 3]
    blocker = tuple(math.floor(v / 0.4 + 0.5) for v in elbow)
    front = tuple(c + d for c, d in zip(cell, FACE_VECTORS[face], strict=True))
    assert blocker not in state.occupant and blocker != front  # a free cell the arm passed
    state.move_module("M5", blocker, 0)  # any module: it only has to be there
    again = kin.confirm(state, pose, cell, face, None)
    if again is not None:
        scene = kin_core.CollisionScene(ARM.model)
        for c in sorted(state.occupant):
            scene.add_box([0.4 * v for v in c], [0.4] * 3, 1 if c == cell else 0)
        assert scene.is_collision_free(base, np.array(again), 1)
        assert not np.allclose(again, joints)


def test_the_scene_follows_each_state_asked_about(kin: ArmKinematics) -> None:
    """Answers about two states, asked in turn, through moves and undo, are those a fresh
    ArmKinematics gives for each state as it is then."""
    a = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    b = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    cell, face = a.cell_of["M9"], 3
    poses = list(kin.poses_reaching([(cell, face)])[:6])

    def answers(k: ArmKinematics, state: WorldState) -> list[tuple[float, ...] | None]:
        return [k.confirm(state, p, cell, face, None) for p in poses]

    free = answers(kin, a)
    assert any(j is not None for j in free)
    m = b.mark()
    p, j = next((p, j) for p, j in zip(poses, free, strict=True) if j is not None)
    base = kin_core.base_transform(p.cell, workspace.offset_index(p.offset), p.orientation, 0.4)
    elbow = base[:3, :3] @ ARM.model.capsules(np.array(j))[1][1] + base[:3, 3]
    b.move_module("M5", tuple(math.floor(v / 0.4 + 0.5) for v in elbow), 0)  # type: ignore[arg-type]
    blocked = answers(kin, b)
    assert blocked != free
    assert blocked == answers(ArmKinematics(ARM, kin.model), b)
    assert answers(kin, a) == free  # back to a: its own scene
    b.undo_to(m)
    assert answers(kin, b) == free


def test_servicer_body_must_not_overlap_a_module(kin: ArmKinematics) -> None:
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    assert kin.servicer_fits(state, state.pose)
    inside = ServicerPose(cell=state.cell_of["M3"], offset=(0, 0, 0), orientation=0)
    assert not kin.servicer_fits(state, inside)


def test_the_body_cells_are_those_the_validator_works_out_itself(kin: ArmKinematics) -> None:
    """The planner's body cells (C++, from the pose kinds' base frames) and the plan
    validator's (numpy, from the pose definition and the arm file's body box) agree for
    every pose kind at cells on both sides of zero, the body fits exactly where no module
    stands in them, and body_occupies answers for exactly those cells."""
    body = ARM.model.description.servicer_body
    validator = servicer_body_cells(tuple(body.center), tuple(body.size), kin.edge)
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    for kind in range(kin_core.POSE_KINDS):
        for x in (-2, 0, 3, 9, 11):
            pose = ServicerPose((x, -1, -1), workspace.offset_vector(kind // 8), kind % 8)
            cells = kin.body_cells(pose)
            assert cells == validator(pose.to_json()), pose
            assert kin.servicer_fits(state, pose) == all(c not in state.occupant for c in cells)
            near = [(x + i, j, k) for i in range(-4, 5) for j in range(-5, 4) for k in range(-5, 4)]
            assert [c for c in near if kin.body_occupies(pose, c)] == sorted(cells), pose


class _CountingConfirmer:
    """The real GraspConfirmer, counting the questions that reach it."""

    def __init__(self, inner: kin_core.GraspConfirmer) -> None:
        self.inner = inner
        self.asked = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def confirm_near(self, *args: Any) -> Any:
        self.asked += 1
        return self.inner.confirm_near(*args)

    def body_fits(self, *args: Any) -> Any:
        self.asked += 1
        return self.inner.body_fits(*args)


def test_an_answer_is_kept_until_the_occupancy_changes(kin: ArmKinematics) -> None:
    """The same question twice in a row reaches the C++ side once; after a move, and after
    its undo, it is asked again and answered for the state as it is then."""
    kin = ArmKinematics(ARM, kin.model)
    counting = _CountingConfirmer(kin.confirmer)
    kin.confirmer = counting  # type: ignore[assignment]
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    cell, face = state.cell_of["M9"], 3
    pose, joints = next((p, j) for p in kin.poses_reaching([(cell, face)])
                        if (j := kin.confirm(state, p, cell, face, None)) is not None)  # fmt: skip
    asked = counting.asked
    assert kin.confirm(state, pose, cell, face, None) == joints
    assert counting.asked == asked
    kin.confirm(state, pose, cell, face, "M9")  # another question: M9 held
    assert counting.asked == asked + 1
    base = kin_core.base_transform(
        pose.cell, workspace.offset_index(pose.offset), pose.orientation, 0.4
    )
    elbow = base[:3, :3] @ ARM.model.capsules(np.array(joints))[1][1] + base[:3, 3]
    m = state.mark()
    state.move_module("M5", tuple(math.floor(v / 0.4 + 0.5) for v in elbow), 0)  # type: ignore[arg-type]
    blocked = kin.confirm(state, pose, cell, face, None)
    assert counting.asked == asked + 2
    assert blocked != joints
    state.undo_to(m)
    assert kin.confirm(state, pose, cell, face, None) == joints
    assert counting.asked == asked + 3


def test_a_body_fit_is_kept_until_the_occupancy_changes(kin: ArmKinematics) -> None:
    kin = ArmKinematics(ARM, kin.model)
    counting = _CountingConfirmer(kin.confirmer)
    kin.confirmer = counting  # type: ignore[assignment]
    state = load_scenario(SCENARIOS / "stack-10-move-1.yaml").state
    pose = state.pose
    assert kin.servicer_fits(state, pose) and kin.servicer_fits(state, pose)
    assert counting.asked == 1
    m = state.mark()
    state.move_module("M9", pose.cell, 0)  # into the body
    assert not kin.servicer_fits(state, pose)
    state.undo_to(m)
    assert kin.servicer_fits(state, pose)
    assert counting.asked == 3


def test_model_answers_are_shared_by_every_arm_kinematics_over_the_model(
    kin: ArmKinematics,
) -> None:
    """What one ArmKinematics asked of the workspace model serves another (shifted to its
    cells), and is what the model itself answers."""
    targets = [((3, 0, 0), 2), ((4, 0, 0), 2)]
    first = list(kin.poses_reaching(targets))
    other = ArmKinematics(ARM, kin.model)
    assert other._relative is kin._relative
    shifted = [((c[0] + 7, c[1] - 2, c[2]), f) for c, f in targets]
    got = list(other.poses_reaching(shifted))
    assert got == [ServicerPose((p.cell[0] + 7, p.cell[1] - 2, p.cell[2]), p.offset,
                                p.orientation) for p in first]  # fmt: skip
    rows = kin.model.poses_reaching_all([((0, 0, 0), 2), ((1, 0, 0), 2)])[0]
    assert len(got) == len(rows) > 0
    assert got[0].cell == (int(rows[0][0]) + 10, int(rows[0][1]) - 2, int(rows[0][2]))


_BENCH_CELLS = [
    (n, k, r) for r in (False, True) for n in (10, 12, 14, 16, 20) for k in (1, 3, 6, 9)
] + [(100, 9, True), (1000, 9, True), (100, 25, True), (100, 50, True)]


@pytest.mark.parametrize(("blocks", "move", "reverse"), _BENCH_CELLS)
def test_the_bench_scenarios_plan_and_validate_with_the_real_kinematics(
    kin: ArmKinematics, blocks: int, move: int, reverse: bool
) -> None:
    """Every scenario bench/paper_tables.py times has a plan with the real arm, as few picks
    as any plan can have, that the independent validator accepts (workspace reach, and the
    servicer body's cells as the validator works them out)."""
    doc = stack_scenario(blocks, move, reverse)
    fresh = ArmKinematics(ARM, kin.model)
    outcome = plan_goals(parse_scenario(doc).state, parse_scenario(doc).goals, fresh)
    assert outcome.steps is not None, outcome.failure
    picks = sum(1 for s in outcome.steps if s["op"] == "pick")
    assert picks == (2 * move - 1 if reverse else move)
    errors = validate_plan(doc, outcome.steps, **arm_validator_kinematics(fresh, ARM))
    assert errors == []


def test_pose_sets_are_the_model_s_shifted_and_existence_agrees(kin: ArmKinematics) -> None:
    """poses_reaching answers relative shapes once and shifts them; its truth value (asked
    without listing) agrees with its length, and every pose it lists reaches every target."""
    shapes = [
        [((0, 0, 0), 0)],
        [((0, 0, 0), 0), ((1, 0, 0), 0)],
        [((0, 0, 0), 2), ((-2, 0, 0), 2)],
        [((0, 0, 0), 1), ((-3, 1, 1), 1)],
        [((0, 0, 0), 0), ((9, 0, 0), 0)],
    ]
    for shape in shapes:
        for shift in [(0, 0, 0), (5, -3, 2)]:
            targets = [((c[0] + shift[0], c[1] + shift[1], c[2] + shift[2]), f) for c, f in shape]
            fresh = ArmKinematics(ARM, kin.model)
            asked_first = bool(fresh.poses_reaching(targets))
            poses = kin.poses_reaching(targets)
            assert asked_first == bool(poses) == (len(poses) > 0)
            for p in list(poses)[:50]:
                assert all(kin.reaches(p, c, f) for c, f in targets)


def _scene_from_state(
    state: WorldState,
    base: tuple[int, int, int],
    target: tuple[int, int, int],
    radius: float,
    held: str | None = None,
) -> list[list[int]]:
    """The scene a confirmation should see, from the state's own modules and faces (world
    directions worked out with world_face, not with the mirror's payload bits), the held
    module left out."""
    rows: list[list[int]] = []
    taken = False
    for cell in sorted(state.occupant):
        m = state.occupant[cell]
        d = [c - b for c, b in zip(cell, base, strict=True)]
        if m == held or sum(x * x for x in d) > radius * radius:
            continue
        taken = taken or cell == target
        rows.append([*d, 1 if cell == target else 0])
        for w in sorted(world_face(state.rot_of[m], f) for f, k in enumerate(state.specs[m].faces)
                        if k != INTERFACE):  # fmt: skip
            rows.append([d[i] + FACE_VECTORS[w][i] for i in range(3)] + [kin_core.NO_TAG])
    if not taken:
        rows.append([*(t - b for t, b in zip(target, base, strict=True)), 1])
    return rows


def test_the_mirrored_scene_follows_turns_moves_and_undo(kin: ArmKinematics) -> None:
    doc = stack_scenario(10, 1)
    doc["modules"][4]["payload"] = {"+z": "camera", "+y": "antenna"}
    state = parse_scenario(doc).state
    radius = ARM.model.reach / 0.4 + math.sqrt(3) / 2 + 0.5
    base, target = (5, -2, -2), (9, 0, 0)
    pose = ServicerPose(base, (1, 1, 1), 0)
    kin.confirm(state, pose, target, 3, None)  # the mirror is made here
    mirror = kin._mirror_of(state)

    def same() -> None:
        assert kin.confirmer.scene_near(mirror.occupancy, base, target) == _scene_from_state(
            state, base, target, radius
        )

    same()
    m = state.mark()
    for rot in (5, 11, 17, 23):
        state.move_module("M4", (4, 0, 0), rot)  # turned where it stands
        same()
    state.move_module("M4", (5, 1, 0), 9)
    state.move_module("M7", (6, -1, 0), 0)
    same()
    state.undo_to(m)
    same()
    assert mirror is kin._mirror_of(state)  # kept in step, not made anew


def test_a_module_without_a_cell_of_its_own_does_not_break_the_scene(kin: ArmKinematics) -> None:
    """Two placements in one cell (a bad snapshot): the state keeps the first; the scene is
    made of what the state has, and nothing fails."""
    specs = {"a": ModuleSpec("a"), "b": ModuleSpec("b", ("camera",) + (INTERFACE,) * 5)}
    cells = {"a": ((0, 0, 0), 0), "b": ((0, 0, 0), 0), "c": ((1, 0, 0), 0)}
    state = WorldState(specs | {"c": ModuleSpec("c")}, cells, [], "a", ServicerPose((0, -3, 0)))
    pose = ServicerPose((0, -3, 0), (0, 0, 0), 0)
    kin.confirm(state, pose, (1, 0, 0), 2, None)
    assert kin.servicer_fits(state, pose)
    scene = kin.confirmer.scene_near(kin._mirror_of(state).occupancy, (0, -3, 0), (1, 0, 0))
    assert scene == [[0, 3, 0, 0], [1, 3, 0, 1]]


def test_reaches_is_the_model_s_quality_lookup(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(5)
    agree = {True: 0, False: 0}
    for _ in range(20000):
        kind = int(rng.integers(64))
        base = tuple(int(v) for v in rng.integers(-50, 50, size=3))
        d = tuple(int(v) for v in rng.integers(-6, 7, size=3))
        face = int(rng.integers(6))
        pose = ServicerPose(base, workspace.offset_vector(kind // 8), kind % 8)  # type: ignore[arg-type]
        cell = (base[0] + d[0], base[1] + d[1], base[2] + d[2])
        want = kin.model.quality(kind, d, face) >= 0
        assert kin.reaches(pose, cell, face) == want
        agree[want] += 1
    assert agree[True] > 100 and agree[False] > 100


def test_a_large_client_is_copied_where_asked_and_kept_in_step(kin: ArmKinematics) -> None:
    """A client in more than COPY_WHOLE_BLOCKS blocks (a 400-module stack: 50) is copied
    block by block as questions reach them; changes in blocks not yet copied are read when a
    question gets there."""
    state = parse_scenario(stack_scenario(400, 1)).state
    radius = kin.confirmer.near_cells
    far, near = (300, -2, -2), (5, -2, -2)

    def same(base: tuple[int, int, int], target: tuple[int, int, int]) -> None:
        kin.servicer_fits(state, ServicerPose(base, (1, 1, 1), 0))  # a question about base
        occupancy = kin._mirror_of(state).occupancy
        assert kin.confirmer.scene_near(occupancy, base, target) == _scene_from_state(
            state, base, target, radius
        )

    same(near, (6, 0, 0))
    assert len(kin._mirror_of(state).occupancy) < 50  # only the blocks around `near`
    m = state.mark()
    state.move_module("M300", (6, 1, 0), 0)  # from a block not copied into a copied one
    state.move_module("M6", (301, 1, 0), 0)  # and the other way
    same(near, (6, 0, 0))
    same(far, (301, 0, 0))
    state.undo_to(m)
    same(near, (6, 0, 0))
    same(far, (300, 0, 0))


def test_block_by_block_copies_answer_as_a_whole_copy(
    kin: ArmKinematics, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Scenes, body checks and whole plans are the same whether the occupancy is copied
    whole or block by block: payloads, negative cells, a held module left out, a block
    changed and changed back before any question reaches it."""
    import oos.executive.domain.occupancy_mirror as om
    from oos.executive.domain.planner import plan_goals

    def scenario() -> Any:
        doc = stack_scenario(12, 9, True)
        for i, m in enumerate(doc["modules"]):
            m["cell"] = [m["cell"][0] - 20, m["cell"][1] - 7, m["cell"][2] - 3]  # below zero
            if i == 5:
                m["payload"] = {"+z": "camera"}
        for g in doc["goal"]:
            g["cell"] = [g["cell"][0] - 20, g["cell"][1] - 7, g["cell"][2] - 3]
        shift = (20, 7, 3)
        doc["servicer"]["cell"] = [
            v - d for v, d in zip(doc["servicer"]["cell"], shift, strict=True)
        ]
        return parse_scenario(doc)

    whole = plan_goals(scenario().state, scenario().goals, ArmKinematics(ARM, kin.model))
    monkeypatch.setattr(om, "COPY_WHOLE_BLOCKS", 0)
    s = scenario()
    lazy_kin = ArmKinematics(ARM, kin.model)
    lazy = plan_goals(s.state, s.goals, lazy_kin)
    assert whole.steps is not None and lazy.steps == whole.steps

    state = scenario().state
    radius = lazy_kin.confirmer.near_cells
    far = ServicerPose((-10, -9, -5), (1, 1, 1), 0)
    m = state.mark()
    state.move_module("M11", (-9, -7, -2), 0)  # far from any question so far, then back
    state.undo_to(m)
    for base in ((-15, -9, -5), far.cell, (-20, -9, -5)):
        pose = ServicerPose(base, (1, 1, 1), 0)
        fresh = ArmKinematics(ARM, kin.model)
        monkeypatch.setattr(om, "COPY_WHOLE_BLOCKS", 10**6)
        want = fresh.servicer_fits(state, pose)
        monkeypatch.setattr(om, "COPY_WHOLE_BLOCKS", 0)
        assert lazy_kin.servicer_fits(state, pose) == want
        for target, held in (((-9, -7, -3), None), ((-12, -6, -3), "M11")):
            occupancy = lazy_kin._mirror_of(state).near(base)
            exclude = -1 if held is None else lazy_kin._mirror_of(state).id(held)
            got = lazy_kin.confirmer.scene_near(occupancy, base, target, exclude)
            by_hand = _scene_from_state(state, base, target, radius, held)
            assert got == by_hand


class _CountingArm(ArmKinematics):
    """ArmKinematics that counts Get Servicer Position's sweeps (its first query)."""

    def __init__(self, inner: ArmKinematics) -> None:
        super().__init__(inner.arm_file, inner.model)
        self.sweeps = 0

    def poses_reaching(self, targets: Any) -> Any:
        if len(targets) == 1:
            self.sweeps += 1
        return super().poses_reaching(targets)


def test_a_failed_servicer_pose_search_is_not_run_again(kin: ArmKinematics) -> None:
    """The face of a stack module that touches its neighbour has no confirmed pose: asked
    again in the same surroundings, the planner answers from its memo without a second
    sweep; a new plan context starts afresh."""
    from oos.executive.domain.heuristics import PlanContext
    from oos.executive.domain.methods import Methods
    from oos.executive.htn import Failure

    counting = _CountingArm(kin)
    state = parse_scenario(stack_scenario(10, 1)).state
    cell = state.cell_of["M5"]
    face = next(f for f in range(6) if state.occupant.get(_step(cell, f)) is not None)
    methods = Methods(PlanContext(counting, ()))
    first = methods.m_position_servicer(state, ((cell, face),), None)
    assert isinstance(first, Failure)
    assert counting.sweeps == 1
    again = methods.m_position_servicer(state, ((cell, face),), None)
    assert isinstance(again, Failure) and again.reason == first.reason
    assert counting.sweeps == 1
    Methods(PlanContext(counting, ())).m_position_servicer(state, ((cell, face),), None)
    assert counting.sweeps == 2


def _step(cell: tuple[int, int, int], face: int) -> tuple[int, int, int]:
    v = FACE_VECTORS[face]
    return (cell[0] + v[0], cell[1] + v[1], cell[2] + v[2])


@pytest.mark.parametrize("name", sorted(p.name for p in SCENARIOS.glob("*.yaml")))
def test_no_infeasibility_proof_refuses_a_packaged_scenario(kin: ArmKinematics, name: str) -> None:
    """The proofs use the real model's complete inverse (every pose reaching a face) and
    still refuse none of the packaged scenarios, which all have plans."""
    from oos.executive.domain.infeasibility import complete_inverse, proof

    assert complete_inverse(kin)
    sc = load_scenario(SCENARIOS / name)
    assert proof(sc.state, sc.goals, ArmKinematics(ARM, kin.model)) is None


def test_fitting_is_servicer_fits_pose_by_pose(
    kin: ArmKinematics, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`fitting` streams the poses of a workspace answer that servicer_fits accepts, in
    order, on a client copied block by block (`OccupancyMirror.around`) and after moves and
    undo; the poses it gives are known to fit afterwards (a lookup); a plain sequence is
    filtered pose by pose."""
    import oos.executive.domain.occupancy_mirror as om
    from oos.executive.domain.pose_answers import LazyPoses

    monkeypatch.setattr(om, "COPY_WHOLE_BLOCKS", 0)
    state = parse_scenario(stack_scenario(60, 1)).state
    lazy = ArmKinematics(ARM, kin.model)
    m = state.mark()
    for moved in (False, True):
        if moved:
            state.move_module("M30", (30, 1, 0), 0)  # onto the stack, in reach of its poses
        for cell, face in (((20, 0, 0), 2), ((30, 0, 0), 4), ((45, 0, 0), 3)):
            poses = lazy.poses_reaching([(cell, face)])
            assert isinstance(poses, LazyPoses) and len(poses) > 500
            fresh = ArmKinematics(ARM, kin.model)  # its copy made for each pose asked
            want = [p for p in poses if fresh.servicer_fits(state, p)]
            assert 0 < len(want) < len(poses)
            assert list(lazy.fitting(state, poses)) == want
            assert all(lazy._mirror_of(state).fits[p] for p in want)
            assert list(lazy.fitting(state, list(poses))) == want
    state.undo_to(m)
    poses = lazy.poses_reaching([((30, 0, 0), 4)])
    fresh = ArmKinematics(ARM, kin.model)
    assert list(lazy.fitting(state, poses)) == [p for p in poses if fresh.servicer_fits(state, p)]
    assert list(lazy.fitting(state, lazy.poses_reaching([((30, 0, 0), 4), ((0, 9, 0), 0)]))) == []


def test_the_copy_around_a_box_of_base_cells_holds_their_scenes(
    kin: ArmKinematics, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`OccupancyMirror.around` copies what every base cell of the box reads (here: corners
    and a middle of a box across block borders), nothing far from it."""
    import oos.executive.domain.occupancy_mirror as om

    monkeypatch.setattr(om, "COPY_WHOLE_BLOCKS", 0)
    state = parse_scenario(stack_scenario(400, 1)).state
    mirror = om.OccupancyMirror(state, kin.confirmer.reach_cells)
    lo, hi = (5, -3, -2), (17, 2, 3)
    occupancy = mirror.around(lo, hi)
    assert len(occupancy) < 60  # the blocks around the box only
    radius = kin.confirmer.near_cells
    for base in (lo, hi, (lo[0], hi[1], lo[2]), (11, 0, 0)):
        target = (base[0] + 1, 0, 0)
        got = kin.confirmer.scene_near(occupancy, base, target)
        assert got == _scene_from_state(state, base, target, radius)
    assert mirror.around(lo, hi) is occupancy and len(occupancy) == len(mirror.occupancy)
