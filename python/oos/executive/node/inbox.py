"""The decision thread's inbox: what Zenoh callbacks hand over, bounded.

Callbacks never block: `put` returns at once. Beyond `limit` items waiting, a telecommand is
refused on the spot (`refuse`, which answers it BUSY so that no telecommand goes
unanswered), and feedback, replies and queries are dropped (the core's reply timeouts,
deadlines and resends recover what they carried; `dropped` counts them). Liveliness changes
are never dropped and go first: per node at most two wait, a flap while the loop is busy
folding to its first and last change, so the last state always arrives.
"""

from __future__ import annotations

import threading
from collections import OrderedDict, deque
from collections.abc import Callable
from typing import Any

__all__ = ["Inbox", "Item"]

Item = tuple[str, Any]


class Inbox:
    """A bounded queue of (kind, value) items; `alive` values are (key, up)."""

    def __init__(self, limit: int = 1000, refuse: Callable[[str, Any], None] | None = None) -> None:
        self.limit = limit
        self.refuse = refuse
        self.dropped = 0
        self._items: deque[Item] = deque()
        self._alive: OrderedDict[str, list[bool]] = OrderedDict()
        self._cond = threading.Condition()

    def put(self, kind: str, value: Any) -> bool:
        """Adds an item; False when it was refused or dropped."""
        with self._cond:
            if kind == "alive":
                key, up = value
                self._fold(key, bool(up))
            elif len(self._items) >= self.limit:
                self.dropped += 1
                refused = True
            else:
                self._items.append((kind, value))
                refused = False
            self._cond.notify()
        if kind != "alive" and refused:
            if kind == "tc" and self.refuse is not None:
                self.refuse(kind, value)
            return False
        return True

    def get(self, timeout: float) -> Item | None:
        """The next item (liveliness changes first), or None after `timeout` seconds."""
        with self._cond:
            if not self._alive and not self._items and timeout > 0:
                self._cond.wait(timeout)
            if self._alive:
                key, changes = next(iter(self._alive.items()))
                up = changes.pop(0)
                if not changes:
                    del self._alive[key]
                return "alive", (key, up)
            return self._items.popleft() if self._items else None

    def __len__(self) -> int:
        with self._cond:
            return len(self._items) + sum(len(c) for c in self._alive.values())

    def _fold(self, key: str, up: bool) -> None:
        changes = self._alive.setdefault(key, [])
        if changes and changes[-1] == up:
            return
        if len(changes) >= 2 and changes[-2] == up:
            changes.pop()  # back to what it was before the last change
        else:
            changes.append(up)
