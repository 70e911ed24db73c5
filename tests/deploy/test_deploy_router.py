"""`oos router` on loopback: routes between its clients, holds its liveliness token, speaks
mutual TLS only with `--tls`, and ends cleanly on SIGTERM and SIGINT."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh
from deploy_helpers import wait

from oos.deploy.processes import free_port
from oos.msgs.session import session_config
from oos.security.certs import make_certs
from oos.security.transport import apply_fragment, tls_settings


@pytest.fixture
def routers() -> Iterator[list[subprocess.Popen[bytes]]]:
    started: list[subprocess.Popen[bytes]] = []
    yield started
    for p in started:
        if p.poll() is None:
            p.kill()
        p.wait(10)


def router(started: list[subprocess.Popen[bytes]], *args: str) -> subprocess.Popen[bytes]:
    """Starts `oos router ARGS` and waits until its --listen port accepts connections (a
    client session would otherwise wait for it forever)."""
    p = subprocess.Popen(
        [sys.executable, "-m", "oos", "router", "--lease-ms", "3000", *args],
        stdin=subprocess.DEVNULL,
    )  # fmt: skip
    started.append(p)
    port = int(args[args.index("--listen") + 1].rsplit(":", 1)[1])

    def listening() -> bool:
        assert p.poll() is None, f"oos router {' '.join(args)} ended with {p.returncode}"
        with socket.socket() as sock:
            return sock.connect_ex(("127.0.0.1", port)) == 0

    wait(listening, 30, f"router on port {port}")
    return p


def tokens(s: zenoh.Session) -> set[str]:
    return {str(r.ok.key_expr) for r in s.liveliness().get("oos/*/alive/*", timeout=1) if r.ok}


def test_two_routers_route_between_their_clients(routers: list[subprocess.Popen[bytes]]) -> None:
    a, b = free_port(), free_port()
    ra = router(routers, "--name", "a", "--listen", f"tcp/127.0.0.1:{a}", "--servicer", "s1")
    router(routers, "--name", "b", "--listen", f"tcp/127.0.0.1:{b}",
           "--connect", f"tcp/127.0.0.1:{a}", "--servicer", "s1", "--servicer", "s2")  # fmt: skip
    ca = zenoh.open(session_config([f"tcp/127.0.0.1:{a}"], lease_ms=3000, mode="client"))
    cb = zenoh.open(session_config([f"tcp/127.0.0.1:{b}"], lease_ms=3000, mode="client"))
    with ca, cb:
        want = {"oos/s1/alive/router-a", "oos/s1/alive/router-b", "oos/s2/alive/router-b"}
        wait(lambda: tokens(cb) >= want, 30, "both routers' tokens")
        got: list[bytes] = []
        sub = cb.declare_subscriber("oos/s1/tm/*", lambda x: got.append(x.payload.to_bytes()))
        wait(lambda: (ca.put("oos/s1/tm/status", b"hello"), got)[1], 20, "a sample across")
        del sub
        ra.send_signal(signal.SIGINT)
        assert ra.wait(15) == 0
        wait(lambda: "oos/s1/alive/router-a" not in tokens(cb), 20, "router a's token gone")


def test_tls_router_refuses_plain_tcp(
    routers: list[subprocess.Popen[bytes]], tmp_path: Path
) -> None:
    tls = tmp_path / "tls"
    make_certs(tls, ["r1", "r2", "probe"])
    p1, p2 = free_port(), free_port()
    r1 = router(routers, "--name", "r1", "--listen", f"tcp/127.0.0.1:{p1}", "--tls", str(tls))
    router(routers, "--name", "r2", "--listen", f"tcp/127.0.0.1:{p2}",
           "--connect", f"tcp/127.0.0.1:{p1}", "--tls", str(tls))  # fmt: skip
    conf = session_config([f"tls/127.0.0.1:{p2}"], lease_ms=3000, mode="client")
    apply_fragment(conf, {"transport/link/protocols": ["tls"],
                          "transport/link/tls": tls_settings(tls, "probe")})  # fmt: skip
    with zenoh.open(conf) as s:
        want = {"oos/servicer1/alive/router-r1", "oos/servicer1/alive/router-r2"}
        wait(lambda: tokens(s) >= want, 30, "both TLS routers' tokens over TLS")
    plain = session_config([f"tcp/127.0.0.1:{p1}"], lease_ms=3000, mode="client")
    plain.insert_json5("connect/timeout_ms", "2000")
    plain.insert_json5("connect/exit_on_failure", "true")
    with pytest.raises(zenoh.ZError):
        zenoh.open(plain)
    r1.send_signal(signal.SIGTERM)
    assert r1.wait(15) == 0


def test_a_router_without_an_endpoint_is_bad_input() -> None:
    r = subprocess.run([sys.executable, "-m", "oos", "router", "--name", "x"],
                       capture_output=True, text=True, timeout=30)  # fmt: skip
    assert r.returncode == 2 and "--listen or --connect" in r.stderr
