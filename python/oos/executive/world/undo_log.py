"""The world state's undo log: every mutation appends its inverse, `undo_to` replays them.

The HTN engine takes `mark()` before an operator and `undo_to(mark)` when it backtracks,
so it never copies the world. A record is a tuple `(method, *args)`, not a closure: most
are never undone, and a tuple costs a fraction of a closure to make and to keep.
"""

from __future__ import annotations

from typing import Any

Undo = tuple[Any, ...]
"""An undo-log record: `(method, *args)`, undone by `method(state, *args)`."""


class UndoLog:
    """The log part of WorldState (the other parts append to `_log`)."""

    _log: list[Undo]

    def mark(self) -> int:
        """A point in the undo log to return to with `undo_to`."""
        return len(self._log)

    def undo_to(self, mark: int) -> None:
        """Revert every mutation made after `mark()` returned `mark`, newest first."""
        log = self._log
        while len(log) > mark:
            undo = log.pop()
            undo[0](self, *undo[1:])
