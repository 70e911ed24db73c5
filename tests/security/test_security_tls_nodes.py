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
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import msgs
from oos.data import ARMS, SCENARIOS
from oos.deploy.processes import Nodes, endpoint, free_port, running_nodes, wait_for
from oos.ground.station import query_status, send
from oos.msgs import keys
from oos.msgs.session import NodeKind, TlsOptions, session_config
from oos.security import Signer, make_certs
from oos.security.provision import Credentials, make_credentials

NS = "oos/servicer1"
LEASE = 1000
SCENARIO = SCENARIOS / "exchange-plate-3x3.yaml"
C = msgs.ReplyCode


@pytest.fixture(scope="module")
def cache_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """A workspace cache built once, shared by every executive of this module."""
    from oos import kin_core
    from oos.kin_core import workspace

    cache = tmp_path_factory.mktemp("cache")
    workspace.load_or_build(kin_core.load_arm(ARMS / "lwr4.yaml"), cache / "workspace.sqlite")
    return {"OOS_CACHE_DIR": str(cache)}


@pytest.fixture
def creds(tmp_path: Path) -> Credentials:
    """The servicer's keys and certificates, plus `mallory`, a certificate of the same CA
    with a name no access-control rule grants."""
    made = make_credentials(tmp_path / "keys")
    make_certs(made.tls, ["mallory"])
    return made


@pytest.fixture
def nodes(tmp_path: Path) -> Iterator[Nodes]:
    with running_nodes(tmp_path / "logs") as n:
        yield n


@pytest.fixture
def sessions() -> Iterator[list[zenoh.Session]]:
    """Sessions opened by a test, closed at its end."""
    opened: list[zenoh.Session] = []
    yield opened
    for s in opened:
        s.close()


def tls_session(
    opened: list[zenoh.Session], tls_dir: Path, name: str, kind: NodeKind, port: int
) -> zenoh.Session:
    """A session presenting `tls_dir/name.pem`, connecting to `port` over TLS."""
    tls = TlsOptions(tls_dir, name, kind)
    session = zenoh.open(session_config(connect=[endpoint(port)], lease_ms=LEASE, tls=tls))
    opened.append(session)
    return session


def logs(nodes: Nodes) -> str:
    """The tail of every node's log, for a failure message."""
    return "\n".join(f"== {n}\n{nodes.log(n)[-2000:]}" for n in ("exec", "sim", "link"))


def arm_alive(session: zenoh.Session) -> bool:
    got = session.liveliness().get(keys.alive(msgs.ARM_NODE, NS), timeout=1)
    return any(r.ok is not None for r in got)


def replies(session: zenoh.Session, key: str, payload: bytes) -> list[zenoh.Reply]:
    return list(session.get(key, payload=payload, timeout=2))


def matching(querier: zenoh.Querier) -> bool:
    status: Any = querier.matching_status  # an object with `.matching` at run time
    return bool(status.matching)


def command(cid: str) -> msgs.ArmCommand:
    step = msgs.Unlock(a=("M1", "-x"), b=("M0", "+x"))
    return msgs.ArmCommand(id=cid, deadline=time.time() + 60, step=step)


def start_sim(nodes: Nodes, tmp_path: Path, creds: Credentials, *flags: str) -> Path:
    report = tmp_path / "arm-report.json"
    args = ["sim", "--scenario", str(SCENARIO), "--speed", "0", "--lease-ms", str(LEASE)]
    nodes.start("sim", [*args, "--report", str(report), *creds.node_flags("sim", True), *flags])
    return report


def test_intruders_on_the_arms_network_get_nothing_done(
    tmp_path: Path, creds: Credentials, nodes: Nodes, sessions: list[zenoh.Session]
) -> None:
    port = free_port()
    report = start_sim(nodes, tmp_path, creds, "--listen", endpoint(port))
    cmd_key, state_key = keys.arm_cmd("worker", NS), keys.arm_state("worker", NS)
    executive = tls_session(sessions, creds.tls, "executive", "executive", port)
    assert wait_for(lambda: arm_alive(executive), 30), nodes.log("sim")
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
            assert not arm_alive(rogue)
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
    tmp_path: Path,
    creds: Credentials,
    nodes: Nodes,
    sessions: list[zenoh.Session],
    cache_env: dict[str, str],
) -> None:
    exec_port, link_port = free_port(), free_port()
    exec_args = ["exec", "--scenario", str(SCENARIO), "--listen", endpoint(exec_port)]
    exec_args += ["--state-db", str(tmp_path / "exec.sqlite"), "--lease-ms", str(LEASE)]
    nodes.start("exec", [*exec_args, *creds.node_flags("exec", True)], cache_env)
    nodes.start("link", ["link", "--listen", str(link_port), "--target", f"127.0.0.1:{exec_port}"])
    report = start_sim(nodes, tmp_path, creds, "--connect", endpoint(link_port))
    ground = tls_session(sessions, creds.tls, "ground", "ground", exec_port)
    observer = Signer.from_key_file(creds.observer_key, tmp_path / "observer.seq")
    try:

        def status() -> msgs.Status | None:
            try:
                return query_status(ground, NS, timeout=2, signer=observer)
            except Exception:
                return None

        def arm_up() -> bool:
            st = status()
            return st is not None and st.links.get(msgs.ARM_NODE) == msgs.LinkState.UP

        assert wait_for(arm_up, 60), nodes.log("exec") + nodes.log("sim") + nodes.log("link")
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
    assert final is not None and final.state == msgs.ExecState.DONE, (final, logs(nodes))
    nodes.stop("sim")
    commands = json.loads(report.read_text())["commands"]
    assert len(commands) == final.step_total


def goal_message(goal_id: str) -> msgs.Goal:
    from oos.executive.scenario.goals import placement_message
    from oos.executive.scenario.loader import load_scenario

    sc = load_scenario(SCENARIO)
    return msgs.Goal(id=goal_id, placements=tuple(placement_message(g) for g in sc.goals))
