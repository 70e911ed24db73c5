"""Property tests: any in-range placement round-trips; any off-grid angle is rejected."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from oos.msgs import DecodeError, Goal, Placement, ReplyCode, decode_tc, encode
from oos.msgs.validate import MAX_CELL_INDEX

cells = st.tuples(*[st.integers(-MAX_CELL_INDEX, MAX_CELL_INDEX)] * 3)
right_angles = st.sampled_from(range(-360, 361, 90))
orientations = st.tuples(right_angles, right_angles, right_angles)
ids = st.text(st.characters(codec="utf-8", exclude_categories=["Z", "C"]), min_size=1, max_size=40)


@given(
    st.lists(st.tuples(ids, cells, orientations), min_size=1, max_size=8, unique_by=(
        lambda p: p[0], lambda p: p[1]
    )),
    ids,
)  # fmt: skip
def test_goals_round_trip(
    placements: list[tuple[str, tuple[int, ...], tuple[int, ...]]], cid: str
) -> None:
    goal = Goal(
        id=cid,
        placements=tuple(Placement(module=m, cell=c, orientation=o) for m, c, o in placements),
    )
    assert decode_tc(encode(goal)) == goal


@given(st.integers(-720, 720).filter(lambda a: a % 90 or abs(a) > 360), st.integers(0, 2))
def test_off_grid_angles_are_validation_errors(angle: int, axis: int) -> None:
    orientation = [0, 0, 0]
    orientation[axis] = angle
    data = (
        b'{"kind":"goal","schema":"oos.tc/1","id":"g","placements":'
        b'[{"module":"M1","cell":[0,0,0],"orientation":%b}]}' % str(orientation).encode()
    )
    try:
        decode_tc(data)
    except DecodeError as err:
        assert err.code is ReplyCode.VALIDATION_ERROR
        assert err.field == "$.placements[0].orientation"
    else:
        raise AssertionError(f"accepted orientation {orientation}")
