"""The anti-replay window: which sequence numbers an SA has accepted (RFC 4303 appendix A).

The state is the highest sequence number accepted so far, `highest`, and a bitmap of the
`size` numbers ending at it: bit i set = `highest - i` was accepted. A new number is

- above `highest`: fresh (the window slides up to it);
- within the window and its bit clear: fresh (a command that arrived out of order);
- within the window with its bit set: already seen, REPLAYED;
- at or below `highest - size`: below the window, REPLAYED (it may never have been seen,
  but the receiver can no longer tell, so it refuses).

Sequence numbers are 64-bit unsigned, 1..SEQ_MAX (0 means "nothing accepted yet").
Rollover is not wrap-around: once SEQ_MAX has been accepted the SA is exhausted and
refuses everything; a new key (SPI) is needed. The signer refuses to sign beyond SEQ_MAX.

`check` reads, `accepted` returns the next state: the caller checks the MAC first and
stores the new state durably before the command acts, so a forged command never moves
the window and a restart never reopens it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "BLOCK",
    "DEFAULT_WINDOW",
    "SEQ_MAX",
    "ReplayWindow",
    "WindowCheck",
    "block_ceiling",
    "block_start",
]

SEQ_MAX = 2**64 - 1
"""The last usable sequence number of an SA."""

DEFAULT_WINDOW = 64
MAX_WINDOW = 4096

BLOCK = 100
"""Sequence numbers per block on the arm link: block b is b*BLOCK+1 .. (b+1)*BLOCK. The
executive reserves a whole block per commit (`Signer(reserve=BLOCK)`) and the arm commits
one ceiling per block (`SecurityAssociationDB(block=BLOCK)`)."""


def block_ceiling(seq: int, block: int) -> int:
    """The last number of the block of `seq` (blocks of `block` numbers from 1), at most
    SEQ_MAX: `block_ceiling(1, 100) == block_ceiling(100, 100) == 100`."""
    return min(-(-seq // block) * block, SEQ_MAX)


def block_start(seq: int, block: int) -> int:
    """The first number of a block at or after `seq` (1 <= seq), at most SEQ_MAX:
    `block_start(1, 100) == 1`, `block_start(2, 100) == 101`."""
    return min(block_ceiling(seq - 1, block) + 1, SEQ_MAX)


@dataclass(frozen=True)
class WindowCheck:
    """Result of `ReplayWindow.check`: fresh or not, and why not."""

    fresh: bool
    reason: str = ""


@dataclass(frozen=True)
class ReplayWindow:
    """Immutable window state; `accepted(seq)` is the state after accepting `seq`."""

    size: int = DEFAULT_WINDOW
    highest: int = 0
    bitmap: int = 0

    def __post_init__(self) -> None:
        if not 1 <= self.size <= MAX_WINDOW:
            raise ValueError(f"window size must be 1..{MAX_WINDOW}, got {self.size}")
        if not 0 <= self.highest <= SEQ_MAX:
            raise ValueError(f"highest sequence number out of range: {self.highest}")
        if not 0 <= self.bitmap < (1 << self.size):
            raise ValueError(f"bitmap wider than the window of {self.size}")

    @property
    def exhausted(self) -> bool:
        """True once SEQ_MAX has been accepted: the SA needs a new key."""
        return self.highest == SEQ_MAX

    def check(self, seq: int) -> WindowCheck:
        """Is `seq` fresh? Does not change the state."""
        if not 1 <= seq <= SEQ_MAX:
            return WindowCheck(False, f"sequence number {seq} outside 1..2^64-1")
        if seq > self.highest:
            return WindowCheck(True)
        offset = self.highest - seq
        if offset >= self.size:
            return WindowCheck(
                False,
                f"sequence number {seq} is below the window "
                f"({self.highest - self.size + 1}..{self.highest})",
            )
        if (self.bitmap >> offset) & 1:
            return WindowCheck(False, f"sequence number {seq} was already accepted")
        return WindowCheck(True)

    def accepted(self, seq: int) -> ReplayWindow:
        """The state after accepting `seq` (which `check` found fresh)."""
        if seq > self.highest:
            shift = seq - self.highest
            mask = (1 << self.size) - 1
            bitmap = ((self.bitmap << shift) | 1) & mask if shift < self.size else 1
            return ReplayWindow(self.size, seq, bitmap)
        return ReplayWindow(self.size, self.highest, self.bitmap | (1 << (self.highest - seq)))

    def to_record(self) -> dict[str, Any]:
        """The window as stored (the SA database) and recorded (a recording's start input):
        numbers as decimal text, the bitmap as hex, so 64-bit values survive JSON and SQLite."""
        return {"size": self.size, "highest": str(self.highest), "bitmap": format(self.bitmap, "x")}

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> ReplayWindow:
        """The window `to_record` wrote."""
        return cls(int(record["size"]), int(record["highest"]), int(record["bitmap"], 16))

    def resized(self, size: int) -> ReplayWindow:
        """The same state under a new window size, never reopening a number.

        Shrinking drops the oldest bits (they fall below the window: refused anyway);
        growing marks the new, older positions as seen, since nothing is known of them.
        """
        if size == self.size:
            return self
        if size < self.size:
            return ReplayWindow(size, self.highest, self.bitmap & ((1 << size) - 1))
        unknown_bits = ((1 << size) - 1) & ~((1 << self.size) - 1)
        return ReplayWindow(size, self.highest, self.bitmap | unknown_bits)
