"""`oos router`: a Zenoh router of its own, a zenoh-python session in `"router"` mode.

    oos router --name ground --listen tcp/0.0.0.0:7447 --connect tcp/127.0.0.1:7461 \\
               --servicer servicer1 --servicer servicer2

Nodes on a host are clients of their host's router (`--mode client --connect` its listen
endpoint); routers connect to each other, directly or through `oos link` on the space link,
and Zenoh routes every key, query and liveliness token between them. The router takes the
session settings of every oos node (msgs.session: no scouting, no gossip, fast reconnect), so
it reaches only the endpoints it is given and a contact window's start is seen at once.

Its liveliness token: `oos/<servicer>/alive/router-<name>` under the namespace of every
servicer it serves (`--servicer`, repeatable). The executive of that servicer and a ground
station see which routers stand between them (`oos ground status --all` lists them); the
executive ignores any node name but `ground` and `arm-worker`, so the token changes nothing
it decides.

With `--tls DIR` (a directory of `oos keys certs`, holding `<name>.pem` and `<name>.key`) the
router speaks mutual TLS only (`tls/` endpoints; `tcp/` ones given are turned into `tls/`).
Its certificate names `localhost` and 127.0.0.1, so a peer connecting to any other address
cannot verify its name: between hosts, connect by a name the certificate carries.
"""

from __future__ import annotations

import logging
import signal
import threading
from collections.abc import Sequence
from pathlib import Path

import zenoh

from oos.msgs import keys
from oos.msgs.session import DEFAULT_LEASE_MS, TlsOptions, session_config

log = logging.getLogger("oos.router")


def router_token(name: str, servicer: str) -> str:
    """The liveliness key of router `name` in the namespace of `servicer`."""
    return keys.alive(f"router-{name}", keys.namespace(servicer))


def router_config(
    listen: Sequence[str],
    connect: Sequence[str],
    lease_ms: int = DEFAULT_LEASE_MS,
    config_file: str | None = None,
    tls: tuple[Path, str] | None = None,
) -> zenoh.Config:
    """The router's session config; `tls` = (directory, node name) for mutual TLS (the
    nodes' `--tls` settings, without access control: a router forwards for everyone)."""
    options = TlsOptions(tls[0], tls[1], kind=None) if tls is not None else None
    return session_config(connect, listen, lease_ms, config_file, mode="router", tls=options)


def run_router(
    conf: zenoh.Config,
    name: str,
    servicers: Sequence[str],
    stop: threading.Event | None = None,
    ready: threading.Event | None = None,
) -> int:
    """Routes until SIGINT/SIGTERM (or `stop`); returns 0. Holds one liveliness token per
    served servicer while it runs, and undeclares them before it closes."""
    stop = stop or threading.Event()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    token_keys = [router_token(name, s) for s in servicers]
    with zenoh.open(conf) as session:
        tokens = [session.liveliness().declare_token(k) for k in token_keys]
        log.info("router %s up (zid %s), tokens %s", name, session.info.zid(), token_keys)
        print(f"router {name}: up, serving {', '.join(servicers) or 'no servicer'}", flush=True)
        if ready is not None:
            ready.set()
        while not stop.wait(0.2):
            pass
        for t in tokens:
            t.undeclare()  # type: ignore[no-untyped-call]
    print(f"router {name}: stopped", flush=True)
    return 0
