"""The link relay in-process over raw TCP: fades hold, cuts reset, latency and rate shape,
and an edge fires on time even while a connection to the target hangs.

Timing is asserted one way only: a lower bound that shaping must respect (a round trip is
never faster than the latencies, a transfer never faster than the rate) or an order of
events (an echo held over a fade arrives after the relay carried out the up edge), never
that something is fast, except for one generous bound on an edge's lateness.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest

from oos.sim.link import Relay
from oos.sim.schedule import Link, parse_schedule

TIMEOUT = 10.0


def _wait(cond: Any, what: str, timeout: float = TIMEOUT) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.005)


class Echo:
    """A TCP server on loopback that echoes every byte back, one thread per connection."""

    def __init__(self) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.accepted = 0
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        with contextlib.suppress(OSError):
            while True:
                conn, _ = self.server.accept()
                self.accepted += 1
                threading.Thread(target=self._echo, args=(conn,), daemon=True).start()

    @staticmethod
    def _echo(conn: socket.socket) -> None:
        with conn, contextlib.suppress(OSError):
            while data := conn.recv(65536):
                conn.sendall(data)

    def close(self) -> None:
        self.server.close()


@contextlib.contextmanager
def relay_to(port: int, doc: Any) -> Iterator[Relay]:
    """A relay to `port` on loopback with the schedule `doc`, run in a thread."""
    out = io.StringIO()
    r = Relay(("127.0.0.1", 0), ("127.0.0.1", port), parse_schedule(doc), out=out)
    t = threading.Thread(target=r.run, daemon=True)
    t.start()
    try:
        _wait(lambda: r.edges_fired, "the relay to start")
        yield r
    finally:
        r.stopping.set()
        t.join(TIMEOUT)
        assert not t.is_alive(), "the relay did not stop"


@pytest.fixture
def echo() -> Iterator[Echo]:
    e = Echo()
    yield e
    e.close()


def _client(relay: Relay) -> socket.socket:
    c = socket.create_connection(("127.0.0.1", relay.port), timeout=TIMEOUT)
    c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return c


def _recv_exactly(c: socket.socket, n: int) -> bytes:
    got = b""
    while len(got) < n:
        part = c.recv(n - len(got))
        if not part:
            raise AssertionError(f"closed after {len(got)} of {n} bytes")
        got += part
    return got


def _closed(c: socket.socket) -> bool:
    """Whether the peer closed or reset `c` (waits up to TIMEOUT)."""
    c.settimeout(TIMEOUT)
    try:
        return c.recv(1) == b""
    except (ConnectionResetError, BrokenPipeError):
        return True
    except TimeoutError:
        return False


def _fired(relay: Relay, link: Link) -> float:
    """When the relay carried out its first edge to `link` (time.monotonic)."""
    return next(at for e, _, at in relay.edges_fired if e.link is link)


def test_a_fade_holds_the_connection_and_delivers_after(echo: Echo) -> None:
    doc = {"blackouts": [{"start": 0.4, "duration": 1.0, "down": "fade"}]}
    with relay_to(echo.port, doc) as relay, _client(relay) as c:
        c.sendall(b"before")
        assert _recv_exactly(c, 6) == b"before"
        _wait(lambda: relay.link is Link.FADE, "the fade")
        c.sendall(b"during")  # held: nothing crosses, nothing is closed
        assert _recv_exactly(c, 6) == b"during"
        arrived = time.monotonic()
        assert arrived >= _fired(relay, Link.UP), "an echo crossed during the fade"
        c.sendall(b"after")
        assert _recv_exactly(c, 5) == b"after"
        assert echo.accepted == 1  # the same connection throughout
    assert "down (fade)" in relay.out.getvalue()


def test_a_cut_resets_and_refuses_until_the_window(echo: Echo) -> None:
    # The first window is long enough for one echo on a loaded machine: the test is about
    # the cut at its end, not about how fast the echo comes back.
    doc = {"windows": [{"start": 0, "end": 1.5}, {"start": 2.5, "end": 1e9}]}
    with relay_to(echo.port, doc) as relay:
        c = _client(relay)
        c.sendall(b"x")
        assert _recv_exactly(c, 1) == b"x"
        _wait(lambda: relay.link is Link.CUT, "the cut")
        assert _closed(c)
        c.close()
        if relay.link is Link.CUT:  # a connection made while cut is reset at once
            with _client(relay) as d:
                assert _closed(d)
        _wait(lambda: relay.link is Link.UP, "the next window")
        with _client(relay) as e:
            e.sendall(b"again")
            assert _recv_exactly(e, 5) == b"again"
    assert "link: cut 1 connection(s)" in relay.out.getvalue()


def test_up_reset_resets_what_the_fade_held(echo: Echo) -> None:
    doc = {"blackouts": [{"start": 0.3, "duration": 0.5, "down": "fade", "up": "reset"}]}
    with relay_to(echo.port, doc) as relay, _client(relay) as c:
        c.sendall(b"a")
        assert _recv_exactly(c, 1) == b"a"
        _wait(lambda: relay.link is Link.FADE, "the fade")
        c.sendall(b"lost")
        assert _closed(c)
        assert time.monotonic() >= _fired(relay, Link.UP)
    assert "1 held connection(s) reset" in relay.out.getvalue()


def test_latency_per_direction_is_a_lower_bound_on_the_round_trip(echo: Echo) -> None:
    doc = {"latency": {"uplink": 0.1, "downlink": 0.15}}
    with relay_to(echo.port, doc) as relay, _client(relay) as c:
        for _ in range(3):
            t = time.monotonic()
            c.sendall(b"ping")
            assert _recv_exactly(c, 4) == b"ping"
            assert time.monotonic() - t >= 0.249


def test_rate_limits_a_transfer_and_keeps_every_byte_in_order(echo: Echo) -> None:
    data = bytes(range(256)) * 200  # 51,200 bytes at 25,600 bytes/s uplink: about 2 s
    with relay_to(echo.port, {"rate": {"uplink": 25600}}) as relay, _client(relay) as c:
        t = time.monotonic()
        sender = threading.Thread(target=c.sendall, args=(data,))
        sender.start()
        got = _recv_exactly(c, len(data))
        sender.join(TIMEOUT)
        assert got == data
        assert time.monotonic() - t >= (len(data) - 256) / 25600


def test_an_edge_fires_while_a_connection_to_the_target_hangs() -> None:
    """A target that never answers (a full accept queue drops the SYN) does not hold up the
    relay: the cut at 0.3 s fires on its timer, long before the 2 s connect timeout."""
    hole = socket.socket()
    hole.bind(("127.0.0.1", 0))
    hole.listen(0)
    port = hole.getsockname()[1]
    fill = []
    for _ in range(4):  # fill the accept queue: further SYNs are dropped
        s = socket.socket()
        s.setblocking(False)
        with contextlib.suppress(BlockingIOError):
            s.connect(("127.0.0.1", port))
        fill.append(s)
    time.sleep(0.1)
    try:
        doc = {"blackouts": [{"start": 0.3, "duration": 5}]}
        with relay_to(port, doc) as relay, _client(relay) as c:
            _wait(lambda: relay.link is Link.CUT, "the cut")
            edge, late, _ = relay.edges_fired[-1]
            assert edge.link is Link.CUT and late < 1.0, f"the edge fired {late:.3f} s late"
            assert _closed(c)
    finally:
        for s in fill:
            s.close()
        hole.close()
