"""`oos link`: the link simulator, a TCP relay with contact windows, fades, latency and rate.

    oos link --listen 7448 --target 127.0.0.1:7447 --schedule passes.yaml

The ground station connects its Zenoh session to `--listen PORT`; every accepted connection
is relayed to `--target` (the executive's Zenoh listen endpoint), uplink (ground -> onboard)
and downlink each with their own one-way latency and rate. The schedule (oos.sim.schedule,
oos/sim/README.md) says when the link is up and how each edge goes: a *cut* resets every
connection, so both peers see a real disconnect at once; a *fade* forwards nothing and
closes nothing, so the peers notice only by lease expiry and blocked publishers, and when
the link comes back what waited is delivered (or, with `up: reset`, the held connections are
reset then). This only works because oos sessions disable scouting and gossip
(msgs.session): the ground cannot find a way around the relay.

One asyncio loop does everything: edges are timers of that loop (on time to about a
millisecond on an idle machine; the relay prints how late each one fired), connections to
the target are made without blocking it, and each direction of each connection is a queue
of (due time, bytes) drained at its rate. Reading stops while a queue is full (or the link
fades), so a slow link pushes back on the sender as TCP would.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
import struct
import sys
import threading
import time
from collections import deque
from typing import Any

from oos.sim.schedule import (
    Direction,
    Edge,
    Link,
    Schedule,
    ScheduleError,
    load_schedule,
    parse_schedule,
)

__all__ = [
    "Direction",
    "Relay",
    "Schedule",
    "ScheduleError",
    "load_schedule",
    "parse_schedule",
]

CONNECT_TIMEOUT = 2.0
"""Seconds a connection to the target may take before the ground side is reset."""
SLICE = 0.01
"""Seconds of traffic a rate-limited direction sends in one write."""
QUEUE_MIN = 256 * 1024
"""Bytes a direction holds before it stops reading (more with a long latency x rate)."""


class _End(asyncio.Protocol):
    """One socket of a relayed connection (the ground's or the target's)."""

    def __init__(self, conn: _Conn, side: str) -> None:
        self.conn = conn
        self.side = side
        self.transport: asyncio.Transport | None = None
        self.paused = False

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        assert isinstance(transport, asyncio.Transport)
        self.transport = transport
        sock = transport.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.conn.made(self)

    def data_received(self, data: bytes) -> None:
        self.conn.pipe_from(self).push(data)

    def eof_received(self) -> bool:
        self.conn.closed_by(self)
        return False

    def connection_lost(self, exc: Exception | None) -> None:
        self.transport = None
        self.conn.closed_by(self)

    def pause_writing(self) -> None:
        self.conn.pipe_to(self).blocked = True

    def resume_writing(self) -> None:
        pipe = self.conn.pipe_to(self)
        pipe.blocked = False
        pipe.kick()

    def reading(self, on: bool) -> None:
        """Read from this socket or not (a full queue, a fade)."""
        if self.transport is None or self.transport.is_closing() or self.paused == (not on):
            return
        self.paused = not on
        if on:
            self.transport.resume_reading()
        else:
            self.transport.pause_reading()

    def reset(self) -> None:
        """Close with RST (linger 0), so the peer learns at once that the link is gone."""
        t, self.transport = self.transport, None
        if t is None:
            return
        sock = t.get_extra_info("socket")
        if sock is not None:
            with contextlib.suppress(OSError):
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        t.abort()


class _Pipe:
    """One direction of one connection: bytes wait `latency` s, then leave at `rate`."""

    def __init__(self, relay: Relay, shape: Direction, src: _End, dst: _End) -> None:
        self.relay = relay
        self.shape = shape
        self.src, self.dst = src, dst
        self.queue: deque[tuple[float, bytes]] = deque()
        self.queued = 0
        self.limit = QUEUE_MIN + int(2 * (shape.rate or 0) * shape.latency)
        self.free_at = 0.0
        self.blocked = False
        self.closing = False
        self._timer: asyncio.TimerHandle | None = None

    def push(self, data: bytes) -> None:
        self.queue.append((self.relay.loop.time() + self.shape.latency, data))
        self.queued += len(data)
        if self.queued > self.limit:
            self.src.reading(False)
        self.kick()

    def kick(self) -> None:
        """Send what is due, or set a timer for when it will be."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        dst = self.dst.transport
        if not self.relay.forwarding or self.blocked or dst is None or dst.is_closing():
            return
        loop = self.relay.loop
        while self.queue:
            due, data = self.queue[0]
            at = max(due, self.free_at)
            if at > loop.time():
                self._timer = loop.call_at(at, self.kick)
                return
            rate = self.shape.rate
            if rate is not None:
                n = max(256, int(rate * SLICE))
                if len(data) > n:
                    self.queue[0] = (due, data[n:])
                    data = data[:n]
                else:
                    self.queue.popleft()
                self.free_at = max(loop.time(), self.free_at) + len(data) / rate
            else:
                self.queue.popleft()
            self.queued -= len(data)
            dst.write(data)
            if self.blocked:
                break
        if self.queued <= self.limit // 2 and self.relay.forwarding:
            self.src.reading(True)
        if not self.queue and self.closing and self.dst.transport is not None:
            self.dst.transport.close()  # the peer closed: after what it sent, close this side

    def stop(self) -> None:
        """Hold everything (a fade): no timer, nothing sent."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None


class _Conn:
    """One relayed connection: the ground's socket, the target's, and a pipe each way."""

    def __init__(self, relay: Relay) -> None:
        self.relay = relay
        self.ground = _End(self, "ground")
        self.onboard = _End(self, "onboard")
        self.up = _Pipe(relay, relay.schedule.uplink, self.ground, self.onboard)
        self.down = _Pipe(relay, relay.schedule.downlink, self.onboard, self.ground)
        self.connecting: asyncio.Task[Any] | None = None
        self.opened = False
        """A connection to the target was made (it is never made twice)."""
        self.dead = False

    def pipe_from(self, end: _End) -> _Pipe:
        return self.up if end is self.ground else self.down

    def pipe_to(self, end: _End) -> _Pipe:
        return self.down if end is self.ground else self.up

    def made(self, end: _End) -> None:
        if end is self.ground:
            self.relay.accepted(self)
        else:
            end.reading(self.relay.forwarding)
            self.up.kick()

    def closed_by(self, end: _End) -> None:
        """A peer closed its side: deliver what it sent, then close the other side."""
        if self.dead:
            return
        other = self.onboard if end is self.ground else self.ground
        if end.transport is None and other.transport is None:
            self.forget()
            return
        toward = self.pipe_from(end)
        toward.closing = True
        self.pipe_to(end).queue.clear()
        if other.transport is None and self.connecting is not None:
            self.reset()  # the target was never reached: nothing to deliver to
            return
        toward.kick()

    def reading(self, on: bool) -> None:
        for end in (self.ground, self.onboard):
            end.reading(on and self.pipe_from(end).queued <= self.pipe_from(end).limit)

    def resume(self) -> None:
        self.reading(True)
        self.up.kick()
        self.down.kick()

    def hold(self) -> None:
        self.reading(False)
        self.up.stop()
        self.down.stop()

    def reset(self) -> None:
        if self.connecting is not None:
            self.connecting.cancel()
        self.up.stop()
        self.down.stop()
        self.ground.reset()
        self.onboard.reset()
        self.forget()

    def forget(self) -> None:
        self.dead = True
        self.relay.conns.discard(self)


class Relay:
    """Accepts on `listen`, relays to `target`, and follows the schedule's edges on time."""

    def __init__(
        self, listen: tuple[str, int], target: tuple[str, int], schedule: Schedule, out: Any = None
    ) -> None:
        self.target = target
        self.schedule = schedule
        self.out = out or sys.stdout
        self.server = socket.create_server(listen, reuse_port=False)
        self.port: int = self.server.getsockname()[1]
        self.stopping = threading.Event()
        self.t0 = time.monotonic()
        self.link = schedule.link_at(0.0)
        self.conns: set[_Conn] = set()
        self.loop: asyncio.AbstractEventLoop
        self.edges_fired: list[tuple[Edge, float, float]] = []
        """Every edge carried out: the edge, how late (s) its timer fired, and the
        `time.monotonic()` when it was carried out."""

    @property
    def forwarding(self) -> bool:
        return self.link is Link.UP

    def say(self, text: str, detail: str = "") -> None:
        """One line of the relay's log on stdout."""
        t = time.monotonic() - self.t0
        print(f"link: {text} at {t:.2f} s{detail}", file=self.out, flush=True)

    def run(self) -> None:
        """Relay until `stopping` is set."""
        asyncio.run(self._main())

    async def _main(self) -> None:
        self.loop = asyncio.get_running_loop()
        base = self.loop.time() - (time.monotonic() - self.t0)  # the schedule's 0 on loop time
        print(f"link: schedule clock starts at monotonic {self.t0:.6f}", file=self.out, flush=True)
        server = await self.loop.create_server(lambda: _Conn(self).ground, sock=self.server)
        first, *rest = self.schedule.edges
        self._edge(first, 0.0)
        for e in rest:
            if e.at < 1e8:  # a window "until 1e9" has no edge worth a timer
                self.loop.call_at(base + e.at, self._fire, e, base + e.at)
        try:
            while not self.stopping.is_set():
                await asyncio.sleep(0.05)
        finally:
            server.close()
            for c in list(self.conns):
                c.reset()
            self.server.close()

    def _fire(self, edge: Edge, when: float) -> None:
        self._edge(edge, self.loop.time() - when)

    def _edge(self, edge: Edge, late: float) -> None:
        """Carry out one edge of the schedule."""
        self.edges_fired.append((edge, late, time.monotonic()))
        self.link = edge.link
        note = f" ({late * 1000:.1f} ms late)"
        if edge.link is Link.UP:
            held = [c for c in self.conns if not c.dead]
            if edge.reset and held:
                for c in held:
                    c.reset()
                note = f", {len(held)} held connection(s) reset{note}"
            self.say("up", note)
            for c in list(self.conns):
                if c.connecting is None and not c.opened:
                    self._connect(c)  # accepted during the fade
                else:
                    c.resume()
        elif edge.link is Link.FADE:
            self.say("down (fade)", note)
            for c in list(self.conns):
                c.hold()
        else:
            self.say("down", note)
            self.cut()

    def accepted(self, conn: _Conn) -> None:
        """A new ground connection: relay it, hold it (fade) or reset it (cut)."""
        if self.link is Link.CUT:
            conn.ground.reset()
            return
        self.conns.add(conn)
        if self.link is Link.FADE:
            conn.ground.reading(False)
            return
        self._connect(conn)

    def _connect(self, conn: _Conn) -> None:
        conn.ground.reading(False)  # until the target is there
        conn.connecting = self.loop.create_task(self._open(conn))

    async def _open(self, conn: _Conn) -> None:
        host, port = self.target
        try:
            await asyncio.wait_for(
                self.loop.create_connection(lambda: conn.onboard, host, port), CONNECT_TIMEOUT
            )
        except (OSError, TimeoutError) as e:
            self.say(f"target {host}:{port} unreachable ({str(e) or 'timeout'})")
            conn.reset()
            return
        finally:
            conn.connecting = None
        conn.opened = True
        if conn.dead:
            conn.onboard.reset()
            return
        conn.reading(self.forwarding)
        conn.up.kick()

    def cut(self) -> None:
        """Reset every relayed connection now."""
        conns = list(self.conns)
        for c in conns:
            c.reset()
        if conns:
            self.say(f"cut {len(conns)} connection(s)")
