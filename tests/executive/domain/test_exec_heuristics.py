"""Get Place Position's ranking: the lazy onward term gives the ranking of the plain sort."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from executive.domain.heuristics import PlanContext, _ranked_onward
from executive.scenario.goals import Goal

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
