"""The feedback outbox: delays, duplicates and loses feedback the way a bad link would.

Feedback goes through one thread with a queue so that an injected delay never blocks the
worker (which must keep the simulated clock of the step) and messages keep their order.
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


class FeedbackOutbox:
    """Publishes `ArmFeedback` on the current publisher after `delay` s, `copies` times."""

    def __init__(self, delay: float = 0.0, duplicate: bool = False) -> None:
        self.delay = delay
        self.copies = 2 if duplicate else 1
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
        while (item := self._queue.get()) is not None:
            due, data = item
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            with self._lock:
                if self._publisher is None:
                    log.info("link down: a delayed feedback was lost")
                    continue
                self._publisher.put(data)
