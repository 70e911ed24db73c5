"""The link relay: a Zenoh subscriber across it hears inside a window, nothing outside."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import zenoh

from oos.msgs.session import session_config
from oos.sim.link import parse_schedule


def test_schedule_forms() -> None:
    w = parse_schedule({"windows": [{"start": 12, "end": 1e9}, {"start": 0, "end": 5}]})
    assert w.up(0) and w.up(4.9) and not w.up(5) and not w.up(11.9) and w.up(12)
    b = parse_schedule({"blackouts": [{"start": 5, "duration": 7}]})
    assert b.windows == (*w.windows[:1], (12.0, float("inf")))
    assert parse_schedule(None).up(1e12)


def test_relay_passes_traffic_only_inside_windows(
    helpers: Any, start_relay: Any, tmp_path: Path
) -> None:
    onboard_port, relay_port = helpers.free_port(), helpers.free_port()
    schedule = tmp_path / "passes.yaml"
    schedule.write_text("blackouts: [{start: 2.5, duration: 2.0}]\n")
    onboard = zenoh.open(session_config(listen=[f"tcp/127.0.0.1:{onboard_port}"], lease_ms=500))
    lines = start_relay(relay_port, onboard_port, schedule)  # its clock has started
    t0 = time.monotonic()
    conf = session_config(connect=[f"tcp/127.0.0.1:{relay_port}"], lease_ms=500)
    # Retry the relay often: zenoh's default backoff (up to 4 s) would blur the window edge.
    conf.insert_json5("connect/retry", "{period_init_ms: 100, period_max_ms: 300}")
    ground = zenoh.open(conf)
    heard: list[float] = []
    stop = threading.Event()
    sub = ground.declare_subscriber("oos/linktest/tick")

    def drain() -> None:
        for _ in sub:
            heard.append(time.monotonic() - t0)

    def talk() -> None:
        pub = onboard.declare_publisher("oos/linktest/tick")
        while not stop.is_set():
            pub.put(b"x")
            time.sleep(0.05)

    threads = [threading.Thread(target=f, daemon=True) for f in (drain, talk)]
    try:
        for t in threads:
            t.start()
        time.sleep(6.0)
    finally:
        stop.set()
        ground.close()
        onboard.close()
    # The relay's clock started just before t0: the blackout is 2.5..4.5 s, a little early.
    assert any(t < 2.3 for t in heard), f"nothing heard before the blackout: {heard[:5]}"
    assert not [t for t in heard if 2.6 < t < 4.4], "heard during the blackout"
    assert any(4.5 < t < 5.5 for t in heard), "nothing heard soon after the link came back"
    out = "".join(lines)
    assert "link: relaying" in out and "link: down" in out and out.count("link: up") == 2, out
