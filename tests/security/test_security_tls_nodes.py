"""`--tls DIR` on the real nodes: a goal reaches done with mutual TLS on every link (the
arm's through `oos link`, which relays the TLS bytes), a certificate of another CA gets no
session, and a good certificate with a name no rule grants connects but its arm command,
or its goal to the executive, is dropped. Every process is stopped at the end of its test.

A negative ("gets nothing") is asserted only after the positive case on the same node
worked, and for access control only once the refused querier sees the arm's queryable, so
that "no reply" can only mean "dropped by the access control".
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import Nodes, endpoint, free_port, wait_for
from oos.ground.station import send
from oos.msgs import keys
from oos.msgs.session import NodeKind, TlsOptions
from oos.security import Signer, make_certs
from oos.security.provision import Credentials, make_credentials

NS = "oos/servicer1"
LEASE = 1000
SCENARIO = SCENARIOS / "exchange-plate-3x3.yaml"
C = msgs.ReplyCode


@pytest.fixture
def creds(tmp_path: Path) -> Credentials:
    """The servicer's keys and certificates, plus `mallory`, a certificate of the same CA
    with a name no access-control rule grants."""
    made = make_credentials(tmp_path / "keys")
    make_certs(made.tls, ["mallory"])
    return made


def tls_session(
    sessions: Any, tls_dir: Path, name: str, kind: NodeKind, port: int
) -> zenoh.Session:
    """A session presenting `tls_dir/name.pem`, connecting to `port` over TLS."""
    return sessions.open(port, LEASE, TlsOptions(tls_dir, name, kind))


def arm_alive(launch: Any, session: zenoh.Session) -> bool:
    return bool(launch.alive(session, msgs.ARM_NODE, NS))


def replies(session: zenoh.Session, key: str, payload: bytes) -> list[zenoh.Reply]:
    return list(session.get(key, payload=payload, timeout=2))


def matching(querier: zenoh.Querier) -> bool:
    status: Any = querier.matching_status  # an object with `.matching` at run time
    return bool(status.matching)


def command(cid: str) -> msgs.ArmCommand:
    step = msgs.Unlock(a=("M1", "-x"), b=("M0", "+x"))
    return msgs.ArmCommand(id=cid, deadline=time.time() + 60, step=step)


def start_sim(launch: Any, nodes: Nodes, tmp_path: Path, creds: Credentials, *flags: str) -> Path:
    flags = (*creds.node_flags("sim", True), *flags)
    return Path(launch.sim(nodes, SCENARIO, tmp_path / "arm-report.json", *flags, lease_ms=LEASE))


def test_intruders_on_the_arms_network_get_nothing_done(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    sessions = client_sessions
    port = free_port()
    report = start_sim(launch, nodes, tmp_path, creds, "--listen", endpoint(port))
    cmd_key, state_key = keys.arm_cmd("worker", NS), keys.arm_state("worker", NS)
    executive = tls_session(sessions, creds.tls, "executive", "executive", port)
    assert wait_for(lambda: arm_alive(launch, executive), 30), nodes.log("sim")
    onboard = Signer.from_key_file(creds.onboard_key, tmp_path / "onboard.seq")
    try:
        request = onboard.sign_bytes(msgs.StateRequest(id="q1"), NS)
        answered = [r.ok for r in replies(executive, state_key, request) if r.ok is not None]
        assert answered, "the executive's certificate gets the arm's state"

        other_ca = tmp_path / "other-ca"
        make_certs(other_ca, ["executive"])
        rogue = tls_session(sessions, other_ca, "executive", "executive", port)
        end = time.monotonic() + 3.0  # several connect retries (period 100..500 ms)
        while time.monotonic() < end:
            assert not arm_alive(launch, rogue)
        assert list(rogue.info.peers_zid()) == []
        assert replies(rogue, cmd_key, onboard.sign_bytes(command("rogue-1"), NS)) == []

        mallory = tls_session(sessions, creds.tls, "mallory", "executive", port)
        querier = mallory.declare_querier(cmd_key)
        assert wait_for(lambda: matching(querier), 30), "mallory sees the arm's queryable"
        assert list(mallory.info.peers_zid()) != []  # connected: the CA signed its certificate
        # Even a correctly signed command (a stolen key) is dropped before the arm sees it.
        assert replies(mallory, cmd_key, onboard.sign_bytes(command("mallory-1"), NS)) == []
        again = onboard.sign_bytes(msgs.StateRequest(id="q2"), NS)
        assert [r.ok for r in replies(executive, state_key, again) if r.ok is not None]
    finally:
        onboard.close()
    nodes.stop("sim")
    assert json.loads(report.read_text())["commands"] == []


def test_a_goal_reaches_done_with_tls_on_every_link(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    sessions = client_sessions
    exec_port, link_port = free_port(), free_port()
    flags = ["--state-db", str(tmp_path / "exec.sqlite"), *creds.node_flags("exec", True)]
    launch.exec(nodes, SCENARIO, exec_port, *flags, lease_ms=LEASE)
    nodes.start("link", ["link", "--listen", str(link_port), "--target", f"127.0.0.1:{exec_port}"])
    report = start_sim(launch, nodes, tmp_path, creds, "--connect", endpoint(link_port))
    ground = tls_session(sessions, creds.tls, "ground", "ground", exec_port)
    observer = Signer.from_key_file(creds.observer_key, tmp_path / "observer.seq")
    try:

        def status() -> msgs.Status | None:
            st: msgs.Status | None = launch.status(ground, NS, observer)
            return st

        up = wait_for(lambda: launch.arm_up(ground, NS, observer), 60)
        assert up, nodes.log("exec") + nodes.log("sim") + nodes.log("link")
        # A certificate of the CA with a name no rule grants, holding the operator's key:
        # it sees the executive's telecommand queryable, and its goal is dropped unanswered.
        mallory = tls_session(sessions, creds.tls, "mallory", "ground", exec_port)
        querier = mallory.declare_querier(keys.tc(NS))
        assert wait_for(lambda: matching(querier), 30), "mallory sees the executive's tc"
        with Signer.from_key_file(creds.operator_key, tmp_path / "stolen.seq") as stolen:
            dropped = send(mallory, NS, goal_message("mallory-goal"), timeout=3, signer=stolen)
        assert dropped.code == C.TIMEOUT, dropped
        submit = ["submit", str(SCENARIO), "--id", "g1", "--connect", endpoint(exec_port)]
        code = (
            "import sys; from oos.cli.main import main; "
            f"sys.exit(main(['ground', *{[*submit, *creds.node_flags('ground', True)]!r}]))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
        )
        assert out.returncode == 0, out.stdout + out.stderr + nodes.log("exec")

        def ended() -> bool:
            st = status()
            return st is not None and st.state in (msgs.ExecState.DONE, msgs.ExecState.HOLDING_SAFE)

        assert wait_for(ended, 120, interval=0.5), nodes.log("exec")
        final = status()
    finally:
        observer.close()
    assert final is not None and final.state == msgs.ExecState.DONE, (final, launch.tails(nodes))
    nodes.stop("sim")
    commands = json.loads(report.read_text())["commands"]
    assert len(commands) == final.step_total


def goal_message(goal_id: str) -> msgs.Goal:
    from oos.executive.scenario.goals import placement_message
    from oos.executive.scenario.loader import load_scenario

    sc = load_scenario(SCENARIO)
    return msgs.Goal(id=goal_id, placements=tuple(placement_message(g) for g in sc.goals))
