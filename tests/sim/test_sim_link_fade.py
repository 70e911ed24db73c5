"""A fade across the relay, as two Zenoh peers see it: silence, then a lease expiry (no
reset), then a new transport once the link is back."""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

import zenoh

from oos.msgs.session import session_config

LEASE_MS = 500


def test_a_fade_is_noticed_by_lease_expiry_and_heals(
    helpers: Any, start_relay: Any, tmp_path: Path
) -> None:
    onboard_port, relay_port = helpers.free_port(), helpers.free_port()
    schedule = tmp_path / "fade.yaml"
    schedule.write_text("blackouts: [{start: 1.5, duration: 3.0, down: fade}]\n")
    onboard = zenoh.open(
        session_config(listen=[f"tcp/127.0.0.1:{onboard_port}"], lease_ms=LEASE_MS)
    )
    events: list[tuple[str, str]] = []  # (what, relay log line count when it happened)
    stop = threading.Event()
    try:
        lines = start_relay(relay_port, onboard_port, schedule)
        ground = zenoh.open(
            session_config(connect=[f"tcp/127.0.0.1:{relay_port}"], lease_ms=LEASE_MS)
        )
        token = onboard.liveliness().declare_token("oos/fadetest/alive/executive")

        def seen(sample: zenoh.Sample) -> None:
            what = "put" if sample.kind == zenoh.SampleKind.PUT else "delete"
            events.append((what, "".join(lines)))

        watcher = ground.liveliness().declare_subscriber("oos/fadetest/alive/*", seen, history=True)
        heard: list[str] = []
        sub = ground.declare_subscriber("oos/fadetest/tick", lambda s: heard.append("".join(lines)))
        pub = onboard.declare_publisher("oos/fadetest/tick")

        def talk() -> None:
            while not stop.is_set():
                pub.put(b"x")
                time.sleep(0.05)

        threading.Thread(target=talk, daemon=True).start()
        helpers.wait_for(lambda: any(w == "put" for w, _ in events), 10, "the token")
        helpers.wait_for(lambda: any(w == "delete" for w, _ in events), 10, "a lease expiry")
        helpers.wait_for(lambda: "".join(lines).count("link: up") == 2, 10, "the link back")
        n = len(heard)
        helpers.wait_for(lambda: len(heard) > n + 5, 15, "ticks after the fade")
        helpers.wait_for(lambda: events[-1][0] == "put", 15, "the token back")
        del watcher, sub, token
        ground.close()
    finally:
        stop.set()
        onboard.close()
    log = "".join(lines)
    delete_log = next(text for w, text in events if w == "delete")
    # The token vanished while the link was faded (the log then shows the fade, not yet
    # the link back), and the relay reset nothing: the peers found out by themselves.
    assert "down (fade)" in delete_log and delete_log.count("link: up") == 1, delete_log
    assert "cut" not in log, log
    # Nothing was heard between the fade and the link coming back.
    assert not [h for h in heard if "down (fade)" in h and h.count("link: up") == 1]
