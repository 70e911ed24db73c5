"""The no-pose memo answers as a memo of whole scene keys would, asking for fewer of them."""

from __future__ import annotations

import random
from collections.abc import Hashable

import pytest
from random_clients import ClientSpec, SeededChooser, random_task

from oos import kin_core
from oos.data import ARMS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.kinematics import Target
from oos.executive.domain.no_pose import NoPoseMemo
from oos.executive.scenario import parse_scenario
from oos.executive.world.geometry import Cell, ring
from oos.executive.world.state import WorldState
from oos.kin_core import workspace

ARM = kin_core.load_arm(ARMS / "lwr4.yaml")


@pytest.fixture(scope="module")
def kin(tmp_path_factory: pytest.TempPathFactory) -> ArmKinematics:
    model, _ = workspace.load_or_build(ARM, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return ArmKinematics(ARM, model)


class _CountingScenes:
    """`kin` with its `search_scene` counted (the memo finds the rest through `inner`)."""

    def __init__(self, inner: ArmKinematics) -> None:
        self.inner = inner
        self.whole_keys = 0

    def search_scene(self, state: WorldState, cell: Cell, face: int, held: str | None) -> Hashable:
        self.whole_keys += 1
        return self.inner.search_scene(state, cell, face, held)


def _client(seed: int) -> WorldState:
    task = random_task(SeededChooser(seed), ClientSpec(100, 5, spares=1), 3, f"memo-{seed}")
    task.doc.update(edge=0.40, arm="lwr4")
    return parse_scenario(task.doc, "<memo>").state


def _shuffle(state: WorldState, rng: random.Random, moves: int) -> None:
    """Move `moves` random modules to random empty cells next to the client (the memo reads
    occupancy only, so the moves need not be legal)."""
    for _ in range(moves):
        m = rng.choice(sorted(m for m in state.cell_of if m != state.anchor))
        around = {n for c in state.occupant for n in ring(c)}
        empty = sorted(around - set(state.occupant))
        state.move_module(m, rng.choice(empty), state.rot_of[m])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_memo_answers_as_whole_keys_would(kin: ArmKinematics, seed: int) -> None:
    rng = random.Random(seed)
    state = _client(seed)
    counted = _CountingScenes(kin)
    memo = NoPoseMemo(counted)  # type: ignore[arg-type]
    plain: set[Hashable] = set()
    targets: list[tuple[Target, str | None]] = []
    for m in sorted(state.cell_of)[:12]:
        held = m if rng.random() < 0.5 else None
        targets.append(((state.cell_of[m], rng.randrange(6)), held))
    for target, held in targets[:6]:  # the failures, in the start scene
        memo.add(state, target, held)
        plain.add(kin.search_scene(state, *target, held))
    assert memo
    failed_faces = {target[1] for target, _ in targets[:6]}
    agreed = hits = 0
    for _ in range(8):
        mark = state.mark()
        _shuffle(state, rng, rng.randrange(0, 3))
        for target, held in targets:
            counted.whole_keys = 0
            got = memo.known(state, target, held)
            assert got == (kin.search_scene(state, *target, held) in plain)
            hits += got
            if target[1] in failed_faces:  # (otherwise no key is needed at all)
                agreed += counted.whole_keys == 0
        state.undo_to(mark)
    assert hits > 0  # the start scene, at least, is known
    assert agreed > 0  # and misses of a failed face are told by the small key alone


def test_no_search_scene_means_nothing_is_known(kin: ArmKinematics) -> None:
    state = _client(4)
    memo = NoPoseMemo(object())  # type: ignore[arg-type]
    target = (state.cell_of[state.anchor], 0)
    memo.add(state, target, None)
    assert not memo and not memo.known(state, target, None)
