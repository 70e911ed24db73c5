"""Get Place Position's ranking: the lazy onward term gives the ranking of the plain sort."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from oos.executive.domain.heuristics import PlanContext, _ranked_onward
from oos.executive.scenario.goals import Goal

Key = tuple[int, int, int, int, int, tuple[int, int, int]]


class _Onward:
    """Kinematics whose only answer is whether a pose reaches a cell and the goal."""

    def __init__(self, onward: set[tuple[int, int, int]]) -> None:
        self.onward = onward
        self.asked: list[tuple[int, int, int]] = []

    def poses_reaching(self, targets: Sequence[Any]) -> list[object]:
        cell = targets[0][0]
        self.asked.append(cell)
        return [object()] if cell in self.onward else []


def _plain(scored: list[tuple[Key, tuple[int, int, int]]], onward: set[Any], k: int) -> list[Any]:
    """The ranking as it was first written: fill in the onward term for every cell, sort."""
    rescored = [((key[0], key[1], 0 if c in onward else 1, *key[3:]), c) for key, c in scored]
    return [c for _, c in sorted(rescored)[:k]]


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.integers(0, 1), st.integers(0, 1), st.integers(0, 2), st.integers(0, 5)),
        max_size=12,
        unique=True,
    ),
    st.data(),
    st.integers(1, 5),
)
def test_lazy_onward_ranks_as_the_plain_sort(
    keys: list[tuple[int, int, int, int]], data: st.DataObject, k: int
) -> None:
    cells = [(i, 0, 0) for i in range(len(keys))]
    scored = sorted(((m, r, 0, b, d, c), c) for (m, r, b, d), c in zip(keys, cells, strict=True))
    onward = set(data.draw(st.lists(st.sampled_from(cells), unique=True)) if cells else [])
    kin = _Onward(onward)
    ctx = PlanContext(kin, (Goal("M", (9, 9, 9), 0),), max_options=k)  # type: ignore[arg-type]
    got = _ranked_onward(ctx, "M", 0, 0, scored)  # grasped by local +x, held unturned
    assert got == _plain(scored, onward, k)
    assert len(set(kin.asked)) == len(kin.asked)  # each cell asked about once at most


def _line_of_60(x0: int, servicer_x: int) -> tuple[Any, PlanContext, tuple[Any, ...]]:
    """A stack of 60 modules along x; every empty cell next to a module at x >= x0 reserved,
    so that Get Place Position's first candidates come at face-step 60 - x0 + 1; the servicer
    at x = `servicer_x`, from where it reaches (with the +x face, M59's grasped face as it
    stands) the cells 2 to 4 before it."""
    from fake_kinematics import FakeKinematics

    from oos.executive.scenario import parse_scenario, stack_scenario
    from oos.executive.world.geometry import ring
    from oos.executive.world.pose import ServicerPose

    sc = parse_scenario(stack_scenario(60, 1))
    state = sc.state
    state.set_pose(ServicerPose((servicer_x, -1, 0)))
    busy = tuple(
        sorted({c for x in range(x0, 60) for c in ring((x, 0, 0)) if c not in state.occupant})
    )
    return state, PlanContext(FakeKinematics(), sc.goals), busy


def test_get_place_position_takes_the_nearest_step_with_candidates_within_20() -> None:
    """Candidates first appear 11 steps from the module (next to x = 49): they are taken,
    though cells the servicer reaches from where it stands lie 7 steps farther."""
    from oos.executive.domain.heuristics import get_place_position

    state, ctx, busy = _line_of_60(50, servicer_x=44)
    assert ctx.kin.reaches(state.pose, (41, -1, 0), 0)
    cells = get_place_position(state, ctx, "M59", (), busy)
    assert cells and all(c[0] == 49 for c in cells)


def test_get_place_position_rates_the_whole_client_past_20_steps() -> None:
    """Candidates first appear 35 steps from the module: the whole client is rated, and the
    cells the servicer reaches from where it stands come first."""
    from oos.executive.domain.heuristics import get_place_position

    state, ctx, busy = _line_of_60(25, servicer_x=7)
    cells = get_place_position(state, ctx, "M59", (), busy)
    assert cells and cells[0][0] < 25  # far past the nearest candidates (next to x = 25)
    assert ctx.kin.reaches(state.pose, cells[0], 0)


class _ConfirmsOnly:
    """Kinematics offering `n` poses for any targets, every body fitting, confirming only
    the pose at rank `yes`; it counts the confirmations asked."""

    def __init__(self, n: int, yes: int) -> None:
        from oos.executive.world.pose import ServicerPose

        self.poses = [ServicerPose((100 + i, 0, 0)) for i in range(n)]
        self.yes = self.poses[yes] if yes < n else None
        self.asked = 0

    def poses_reaching(self, targets: Sequence[Any]) -> list[Any]:
        return self.poses

    def servicer_fits(self, state: Any, pose: Any) -> bool:
        return True

    def confirm(self, state: Any, pose: Any, cell: Any, face: int, held: Any) -> Any:
        self.asked += 1
        return (0.0,) * 7 if pose == self.yes else None


def _first_pose(kin: _ConfirmsOnly) -> Any:
    from oos.executive.domain.heuristics import servicer_positions
    from oos.executive.scenario import parse_scenario, stack_scenario

    state = parse_scenario(stack_scenario(3, 1)).state
    targets = (((2, 0, 0), 0), ((0, 0, 0), 0))  # two targets: the shorter prefix is tried too
    return next(servicer_positions(state, kin, targets, None), None)  # type: ignore[arg-type]


def test_get_servicer_position_confirms_at_most_its_breadth() -> None:
    """The pose ranked last of the breadth is found; the one after it is not looked for, and
    a search that finds nothing asks no more than the breadth (no pose twice)."""
    from oos.executive.domain.heuristics import CONFIRMS_PER_SEARCH as N

    last = _ConfirmsOnly(N + 50, N - 1)
    assert _first_pose(last) == last.poses[N - 1] and last.asked == N
    beyond = _ConfirmsOnly(N + 50, N)
    assert _first_pose(beyond) is None and beyond.asked == N
