"""Telemetry to the ground over a link that comes and goes (docs/executive.md#telemetry).

Messages are kept in `seq` order and sent by a thread of their own (never the decision
thread: a publisher may block while the link fades). While the ground's liveliness token is
present they go out at once; while it is absent they wait. A message sent counts as
delivered only once the ground has stayed present for two leases after it; when the ground
goes, everything sent within two leases before is queued again, so a contact window that
closes at once loses nothing. The ground drops repeats by `seq`.

Bounded: beyond `limit` messages or `limit_bytes`, the oldest status and world messages are
dropped, but never the latest of each, and never an event or a plan (their number is
bounded by the decisions made). The caller persists what it hands over (`decider`), and
after a restart hands the undelivered messages back (`restore`).
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Iterable

import msgspec

__all__ = ["Row", "TelemetryBuffer"]

Sender = Callable[[str, bytes], None]
Row = tuple[int, str, bytes]
"""(seq, key, payload)."""
_DROPPABLE = ("status", "world")


class _Seq(msgspec.Struct):
    seq: int = -1


_SEQ = msgspec.json.Decoder(_Seq)


class _Kept:
    __slots__ = ("key", "kind", "payload", "sent_at")

    def __init__(self, key: str, payload: bytes) -> None:
        self.key, self.payload = key, payload
        self.kind = key.rsplit("/", 1)[-1]
        self.sent_at: float | None = None


class TelemetryBuffer:
    """Ordered, bounded delivery of telemetry; `send` runs in the buffer's own thread (or,
    with `threaded=False`, in `pump`). A `send` of None only keeps messages (no downlink)."""

    LIMIT = 20_000
    LIMIT_BYTES = 16 * 1024 * 1024

    def __init__(
        self,
        send: Sender | None,
        lease_s: float,
        limit: int = LIMIT,
        limit_bytes: int = LIMIT_BYTES,
        threaded: bool = True,
    ) -> None:
        self._send = send
        self._lease = lease_s
        self._limit, self._limit_bytes = limit, limit_bytes
        self._rows: OrderedDict[int, _Kept] = OrderedDict()
        self._queue: deque[int] = deque()
        self._droppable: dict[str, deque[int]] = {k: deque() for k in _DROPPABLE}
        self._latest: dict[str, int] = {}
        self._bytes = 0
        self._settled: list[int] = []
        self._in_flight = 0
        self._up_since = 0.0
        self.dropped = 0
        self.ground_up = False
        self._closed = False
        self._cond = threading.Condition()
        self._thread: threading.Thread | None = None
        if threaded and send is not None:
            self._thread = threading.Thread(target=self._run, name="downlink", daemon=True)
            self._thread.start()

    # -- the decision thread's side ------------------------------------------------------
    def publish(self, key: str, payload: bytes) -> None:
        """Queues one message (its seq is read from the payload)."""
        self.put([(_SEQ.decode(payload).seq, key, payload)])

    def put(self, rows: Iterable[Row]) -> None:
        """Queues messages (already persisted by the caller), in the order given."""
        with self._cond:
            for seq, key, payload in rows:
                self._add(seq, key, payload)
            self._bound()
            self._cond.notify_all()
        if self._thread is None:
            self.pump()

    def restore(self, rows: Iterable[Row]) -> None:
        """After a restart: the messages not known to be delivered, to send again."""
        self.put(rows)

    def ground_lost(self) -> None:
        """The ground's token went: what went out within two leases may be lost: again."""
        with self._cond:
            self.ground_up = False
            cutoff = time.monotonic() - 2 * self._lease
            again = [
                s for s, r in self._rows.items() if r.sent_at is not None and r.sent_at >= cutoff
            ]
            for s in again:
                self._rows[s].sent_at = None
            if again:
                self._queue = deque(sorted([*again, *self._queue]))

    def ground_back(self) -> None:
        """The ground's token is there: the sender delivers what waits, in order."""
        with self._cond:
            self.ground_up = True
            self._up_since = time.monotonic()
            self._cond.notify_all()
        if self._thread is None:
            self.pump()

    def take_settled(self) -> list[int]:
        """Seqs delivered (or dropped) since the last call: the caller may forget them."""
        with self._cond:
            self._settle()
            settled, self._settled = self._settled, []
            return settled

    def waiting(self) -> list[Row]:
        """Every message not yet known to be delivered, in seq order."""
        with self._cond:
            return [(s, r.key, r.payload) for s, r in sorted(self._rows.items())]

    def drain(self, timeout: float) -> bool:
        """Waits until nothing is left to send (with the ground there); False on timeout."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._queue_live() or self._in_flight:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(2.0)

    def pump(self) -> int:
        """Sends what can go now in the calling thread (`threaded=False`); how many."""
        n = 0
        while (taken := self._next()) is not None:
            self._deliver(taken)
            n += 1
        return n

    # -- inside ---------------------------------------------------------------------------
    def _add(self, seq: int, key: str, payload: bytes) -> None:
        if seq in self._rows:
            return
        row = _Kept(key, payload)
        self._rows[seq] = row
        self._queue.append(seq)
        self._bytes += len(payload)
        if row.kind in self._droppable:
            self._droppable[row.kind].append(seq)
            self._latest[row.kind] = max(seq, self._latest.get(row.kind, seq))

    def _bound(self) -> None:
        """Drops the oldest status and world messages (never the latest) while over."""
        while len(self._rows) > self._limit or self._bytes > self._limit_bytes:
            heads = [(q[0], kind) for kind, q in self._droppable.items()
                     if q and q[0] != self._latest.get(kind)]  # fmt: skip
            if not heads:
                return
            seq, kind = min(heads)
            self._droppable[kind].popleft()
            row = self._rows.pop(seq, None)
            if row is not None:
                self._bytes -= len(row.payload)
                self._settled.append(seq)
                self.dropped += 1

    def _forget(self, seq: int) -> None:
        row = self._rows.pop(seq, None)
        if row is not None:
            self._bytes -= len(row.payload)
            self._settled.append(seq)

    def _settle(self) -> None:
        """Sent while the ground stayed for two leases since: delivered."""
        if not self.ground_up:
            return
        cutoff = time.monotonic() - 2 * self._lease
        done = [s for s, r in self._rows.items()
                if r.sent_at is not None and self._up_since <= r.sent_at < cutoff]  # fmt: skip
        for s in done:
            self._forget(s)

    def _queue_live(self) -> bool:
        return self.ground_up and any(s in self._rows for s in self._queue)

    def _next(self) -> tuple[int, _Kept] | None:
        with self._cond:
            if self._closed or not self.ground_up or self._send is None:
                return None
            while self._queue:
                seq = self._queue.popleft()
                row = self._rows.get(seq)
                if row is not None and row.sent_at is None:
                    row.sent_at = time.monotonic()
                    self._in_flight += 1
                    return seq, row
            return None

    def _deliver(self, taken: tuple[int, _Kept]) -> bool:
        """Sends one message; False (and queued again) when the publisher failed."""
        seq, row = taken
        ok = False
        try:
            assert self._send is not None
            self._send(row.key, row.payload)
            ok = True
        finally:
            with self._cond:
                self._in_flight -= 1
                if not ok and seq in self._rows:
                    row.sent_at = None
                    self._queue.appendleft(seq)
                self._cond.notify_all()
        return ok

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._closed and not (self.ground_up and self._queue):
                    self._cond.wait(1.0)
                if self._closed:
                    return
            taken = self._next()
            if taken is None:
                continue
            try:
                self._deliver(taken)
            except Exception:  # the publisher failed: try again shortly
                time.sleep(0.1)
