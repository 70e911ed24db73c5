"""Telemetry to the ground, buffered while the ground link is down (docs/domain.md#replanning).

Every message is kept in order. While the ground's liveliness token is present messages go
out at once; while it is absent they wait. When it comes back, everything published since
shortly before the loss was noticed (a lease's worth: the ground may already have been gone)
is sent again in order; the ground drops repeats by `seq`. So nothing is lost, in the order
of `seq`.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

Sender = Callable[[str, bytes], None]


class TelemetryBuffer:
    """Ordered, loss-free delivery of (key, payload) pairs over a link that comes and goes."""

    def __init__(self, send: Sender, lease_s: float, keep: int = 100_000) -> None:
        self._send = send
        self._lease = lease_s
        self._recent: deque[tuple[float, str, bytes]] = deque(maxlen=keep)
        self._waiting: list[tuple[str, bytes]] = []
        self.ground_up = False

    def publish(self, key: str, payload: bytes) -> None:
        """Sends now when the ground is there, else keeps it for later."""
        now = time.monotonic()
        self._recent.append((now, key, payload))
        if self.ground_up:
            self._send(key, payload)
        else:
            self._waiting.append((key, payload))

    def ground_lost(self) -> None:
        """The ground's token went away: what went out within a lease before may be lost too."""
        self.ground_up = False
        cutoff = time.monotonic() - 2 * self._lease
        self._waiting = [(k, p) for t, k, p in self._recent if t >= cutoff] + self._waiting

    def ground_back(self) -> int:
        """The ground is back: deliver what waited, in order; returns how many."""
        self.ground_up = True
        waiting, self._waiting = self._waiting, []
        for key, payload in waiting:
            self._send(key, payload)
        return len(waiting)
