"""`oos record --out FILE`: a ground-side recorder node writing everything under the
namespace to MCAP (one channel per key expression), liveliness changes included.

It holds the `ground` liveliness token by default, so the executive delivers the telemetry
it buffered during a blackout to it as to any ground station. Samples are taken from a
channel in the main loop (no work in Zenoh callbacks) and written with the time they came
(log time; foxglove's writer keeps no separate publish time).
"""

from __future__ import annotations

import json
import signal
import threading
import time
from pathlib import Path

import zenoh

from oos.executive.recording.mcap_log import McapLog
from oos.msgs import keys


def record(
    conf: zenoh.Config,
    ns: str,
    out: Path,
    metadata: dict[str, str],
    as_ground: bool = True,
    stop: threading.Event | None = None,
    ready: threading.Event | None = None,
) -> int:
    """Records until SIGINT/SIGTERM (or `stop`); returns the number of messages written."""
    stop = stop or threading.Event()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    log = McapLog(out, {"namespace": ns, "recorder": "ground", **metadata})
    try:
        with zenoh.open(conf) as session:
            data = session.declare_subscriber(
                keys.all_keys(ns), zenoh.handlers.FifoChannel(1 << 20)
            )
            alive = session.liveliness().declare_subscriber(keys.all_alive(ns), history=True)
            token = (
                session.liveliness().declare_token(keys.alive("ground", ns)) if as_ground else None
            )
            if ready is not None:
                ready.set()
            last_flush = time.monotonic()
            while not stop.is_set():
                got = False
                while (s := data.try_recv()) is not None:
                    got = True
                    log.write(str(s.key_expr), s.payload.to_bytes(), time.time_ns())
                while (a := alive.try_recv()) is not None:
                    got = True
                    up = a.kind == zenoh.SampleKind.PUT
                    log.write(str(a.key_expr), json.dumps({"alive": up}).encode(), time.time_ns())
                if time.monotonic() - last_flush > 1.0:
                    log.flush()
                    last_flush = time.monotonic()
                if not got:
                    time.sleep(0.0005)
            if token is not None:
                token.undeclare()  # type: ignore[no-untyped-call]
    finally:
        log.close()
    return log.count
