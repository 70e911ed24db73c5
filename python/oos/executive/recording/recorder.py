"""`oos record --out FILE`: a ground-side recorder node writing everything under the
namespace to MCAP (one channel per key expression), liveliness changes included.

It holds the `ground` liveliness token by default, so the executive delivers the telemetry
it buffered during a blackout to it as to any ground station. Samples are taken from a
channel in the main loop (no work in Zenoh callbacks) and written with the time they came
(log time; foxglove's writer keeps no separate publish time).

`record_fleet` records several servicers, or every one (`oos record --all`), into one file:
each keeps its own key expressions (`oos/<id>/...`), so the file tells them apart; when it
stops it adds each executive's onboard recording (ground.fleet_recording), so that `oos
replay --verify` checks every executive from the one file.
"""

from __future__ import annotations

import json
import signal
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from oos import msgs
from oos.executive.recording.mcap_log import McapLog
from oos.msgs import keys

if TYPE_CHECKING:
    from oos.security import Signer

ALL_SERVICERS = "oos/*"
"""Every servicer's namespace (`keys.namespace(id)` is `oos/<id>`)."""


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
    meta = {"namespace": ns, "recorder": "ground", **metadata}
    return record_fleet(conf, [ns], out, meta, as_ground, stop, ready)


def record_fleet(
    conf: zenoh.Config,
    namespaces: Sequence[str] | None,
    out: Path,
    metadata: dict[str, str],
    as_ground: bool = True,
    stop: threading.Event | None = None,
    ready: threading.Event | None = None,
    signer: Signer | None = None,
) -> int:
    """Records several servicers into one file (`namespaces`, or None for every servicer
    there is: `oos/**`, a `ground` token for each servicer whose executive shows up).
    `signer` signs the fetch-log queries of the onboard recordings added at the end."""
    stop = stop or threading.Event()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    meta = {"recorder": "ground", **metadata}
    if namespaces is not None:
        meta.setdefault("namespace", ",".join(namespaces))
    else:
        meta.setdefault("namespace", ALL_SERVICERS)
    log = McapLog(out, meta)
    try:
        with zenoh.open(conf) as session:
            selectors = [ALL_SERVICERS] if namespaces is None else list(namespaces)
            subs = [
                session.declare_subscriber(f"{s}/**", zenoh.handlers.FifoChannel(1 << 20))
                for s in selectors
            ]
            alive = [
                session.liveliness().declare_subscriber(f"{s}/alive/*", history=True)
                for s in selectors
            ]
            tokens: dict[str, zenoh.LivelinessToken] = {}
            seen: dict[str, None] = dict.fromkeys(namespaces or ())

            def hold_ground(ns: str) -> None:
                seen[ns] = None
                if as_ground and ns not in tokens:
                    ground = keys.alive(msgs.GROUND_NODE, ns)
                    tokens[ns] = session.liveliness().declare_token(ground)

            for ns in namespaces or ():
                hold_ground(ns)
            if ready is not None:
                ready.set()
            last_flush = time.monotonic()
            while not stop.is_set():
                got = False
                for data in subs:
                    while (s := data.try_recv()) is not None:
                        got = True
                        log.write(str(s.key_expr), s.payload.to_bytes(), time.time_ns())
                for a in alive:
                    while (x := a.try_recv()) is not None:
                        got = True
                        up = x.kind == zenoh.SampleKind.PUT
                        key = str(x.key_expr)
                        log.write(key, json.dumps({"alive": up}).encode(), time.time_ns())
                        if up and key.endswith("/alive/executive"):
                            hold_ground(key.removesuffix("/alive/executive"))
                if time.monotonic() - last_flush > 1.0:
                    log.flush()
                    last_flush = time.monotonic()
                if not got:
                    time.sleep(0.0005)
            if len(seen) > 1 or namespaces is None:  # a fleet: its executives' own recordings
                from oos.ground.fleet_recording import embed_onboard

                servicers = [ns.split("/", 1)[1] for ns in seen]
                for line in embed_onboard(log, session, servicers, signer):
                    print(f"record: {line}", flush=True)
            for token in tokens.values():
                token.undeclare()  # type: ignore[no-untyped-call]
    finally:
        log.close()
    return log.count
