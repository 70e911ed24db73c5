"""`make soak`: presence under CPU starvation, with a real executive process.

The executive is starved two ways while a ground station sends it telecommands: busy
processes on every core, and the executive stopped outright (SIGSTOP) for `STALL_S` every
`PERIOD_S`, which is what a starved process looks like to its peers. Every telecommand must
still be answered, and the executive must not see the ground's link go. The session lease
(`msgs.session.DEFAULT_LEASE_MS`) is what makes that hold: a peer silent for longer than
the lease counts as gone, and the queries it had open die with the session.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.ground.station import send
from oos.msgs import keys
from oos.msgs.session import DEFAULT_LEASE_MS, session_config
from oos.security import Signer
from oos.security.provision import Credentials

NS = keys.DEFAULT_NS
TELECOMMANDS = 1000
HOGS = 2 * (os.cpu_count() or 2)
STALL_S, PERIOD_S = 1.2, 3.0


@pytest.fixture
def hogs() -> Iterator[None]:
    """Busy processes on every core, for as long as the test runs."""
    children = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(HOGS)]
    try:
        yield
    finally:
        for c in children:
            c.kill()
            c.wait(10)


def stall(pid: int, done: threading.Event) -> None:
    """Stops the process for STALL_S every PERIOD_S until `done`."""
    while not done.wait(PERIOD_S - STALL_S):
        os.kill(pid, signal.SIGSTOP)
        time.sleep(STALL_S)
        os.kill(pid, signal.SIGCONT)


@pytest.mark.soak
def test_no_telecommand_goes_unanswered_and_no_link_is_lost_under_starvation(
    tmp_path: Path, launch: Any, hogs: None, credentials: Credentials
) -> None:
    port = free_port()
    scenario = SCENARIOS / "stack-10-move-3.yaml"
    with running_nodes(tmp_path / "logs") as nodes:
        flags = ["--windows", str(tmp_path / "windows.sqlite"), *credentials.node_flags("exec")]
        child = launch.exec(nodes, scenario, port, *flags, lease_ms=DEFAULT_LEASE_MS)
        signer = Signer.from_key_file(credentials.operator_key, tmp_path / "seq.sqlite")
        conf = session_config(connect=[endpoint(port)], lease_ms=DEFAULT_LEASE_MS)
        with zenoh.open(conf) as ground:
            events: list[msgs.Event] = []
            sub = ground.declare_subscriber(
                keys.tm_event(NS),
                lambda s: events.append(msgs.decode(s.payload.to_bytes(), msgs.Event)),
            )
            token = ground.liveliness().declare_token(keys.alive("ground", NS))
            up = wait_for(
                lambda: (
                    send(ground, NS, msgs.Pause(id=f"w{time.monotonic()}"), 2.0, signer).code
                    != msgs.ReplyCode.TIMEOUT
                ),
                120,
            )
            assert up, nodes.log("exec")
            done = threading.Event()
            staller = threading.Thread(target=stall, args=(child.pid, done), daemon=True)
            staller.start()
            unanswered = 0
            try:
                for i in range(TELECOMMANDS):
                    ack = send(ground, NS, msgs.Pause(id=f"p{i}"), 10.0, signer)
                    unanswered += ack.code == msgs.ReplyCode.TIMEOUT
                    time.sleep(0.01)
            finally:
                done.set()
                staller.join(PERIOD_S + 1)
                os.kill(child.pid, signal.SIGCONT)
            del sub, token
    lost = [e.message for e in events if e.kind == "link_lost"]
    assert unanswered == 0
    assert lost == []
