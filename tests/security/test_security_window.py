"""The anti-replay window against a model that remembers every number (a set)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from oos.security.window import SEQ_MAX, ReplayWindow

SIZE = 8


@given(st.lists(st.integers(1, 60), max_size=80))
def test_the_window_accepts_exactly_what_a_perfect_memory_would_within_its_reach(
    arrivals: list[int],
) -> None:
    """Fresh = never accepted and within `size` of the highest accepted, or above it."""
    win, seen = ReplayWindow(SIZE), set[int]()
    for seq in arrivals:
        highest = max(seen, default=0)
        expected = seq not in seen and (seq > highest or highest - seq < SIZE)
        assert win.check(seq).fresh == expected
        if expected:
            win = win.accepted(seq)
            seen.add(seq)
        assert win.highest == max(seen, default=0)


def test_reasons_name_the_refusal() -> None:
    win = ReplayWindow(SIZE).accepted(20)
    assert win.check(20).reason == "sequence number 20 was already accepted"
    assert win.check(12).reason == "sequence number 12 is below the window (13..20)"
    assert win.check(13).fresh and win.check(21).fresh
    assert not win.check(0).fresh and not win.check(SEQ_MAX + 1).fresh


def test_a_jump_wider_than_the_window_keeps_only_the_new_number() -> None:
    win = ReplayWindow(SIZE).accepted(1).accepted(2).accepted(100)
    assert (win.highest, win.bitmap) == (100, 1)


def test_the_last_number_exhausts_the_sa() -> None:
    win = ReplayWindow().accepted(SEQ_MAX)
    assert win.exhausted and win.highest == SEQ_MAX


def test_resizing_never_reopens_a_number() -> None:
    win = ReplayWindow(4).accepted(10).accepted(8)  # 10, 8 seen; 9, 7 unseen
    grown = win.resized(8)
    assert grown.check(9).fresh and grown.check(7).fresh
    assert not grown.check(6).fresh  # was below the old window: now marked seen
    assert not grown.check(3).fresh
    shrunk = win.resized(2)
    assert not shrunk.check(8).fresh  # below the smaller window
    assert shrunk.check(9).fresh


@pytest.mark.parametrize("size", [0, 4097])
def test_window_sizes_out_of_range_are_refused(size: int) -> None:
    with pytest.raises(ValueError, match="window size"):
        ReplayWindow(size)
