"""The feedback outbox: delays, duplicates, reorders and loses feedback as a bad link would.

Feedback goes through one thread with a queue so that an injected delay never blocks the
worker (which must keep the simulated clock of the step) and messages keep their order,
unless reordering is injected: then every two consecutive messages go out swapped (a
`running` after the `succeeded` it preceded), and a message without a successor goes out
alone after `REORDER_HOLD` s.
While the Zenoh session is closed (an injected link drop) there is no publisher, and every
message sent or falling due meanwhile is dropped, as it would be on a real dead link.
"""

from __future__ import annotations

import logging
import queue
import threading
import time

import zenoh

from oos import msgs

log = logging.getLogger("oos.sim.arm")

REORDER_HOLD = 0.2
"""Seconds a message waits for a successor to swap with before it goes out alone."""


class FeedbackOutbox:
    """Publishes `ArmFeedback` on the current publisher after `delay` s, `copies` times."""

    def __init__(self, delay: float = 0.0, duplicate: bool = False, reorder: bool = False) -> None:
        self.delay = delay
        self.copies = 2 if duplicate else 1
        self.reorder = reorder
        self._queue: queue.Queue[tuple[float, bytes] | None] = queue.Queue()
        self._publisher: zenoh.Publisher | None = None
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="feedback", daemon=True)
        self._thread.start()

    def attach(self, publisher: zenoh.Publisher | None) -> None:
        """Use `publisher` from now on; None while the link is down (messages are lost)."""
        with self._lock:
            self._publisher = publisher

    def send(self, feedback: msgs.ArmFeedback) -> None:
        """Queue one feedback (lost at once if the link is down)."""
        with self._lock:
            if self._publisher is None:
                log.info("link down: feedback %s %s lost", feedback.id, feedback.status)
                return
        data = msgs.encode(feedback)
        due = time.monotonic() + self.delay
        for _ in range(self.copies):
            self._queue.put((due, data))

    def close(self) -> None:
        """Stop the thread after what is already due has gone out."""
        self._queue.put(None)
        self._thread.join(timeout=self.delay + 2.0)

    def _run(self) -> None:
        held: bytes | None = None
        while True:
            try:
                item = self._queue.get(timeout=REORDER_HOLD if held is not None else None)
            except queue.Empty:
                self._put(held)  # no successor came: out alone
                held = None
                continue
            if item is None:
                break
            due, data = item
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            if not self.reorder:
                self._put(data)
            elif held is None:
                held = data
            else:
                self._put(data)
                self._put(held)
                held = None
        if held is not None:
            self._put(held)

    def _put(self, data: bytes | None) -> None:
        with self._lock:
            if self._publisher is None:
                log.info("link down: a delayed feedback was lost")
                return
            if data is not None:
                self._publisher.put(data)
