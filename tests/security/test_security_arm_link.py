"""The arm link over real processes: the arm (`oos sim --keys`) acts only on requests
signed with an onboard key, and the executive (`oos exec --arm-key`) signs all of its own.

The refusals are checked from a second Zenoh session connected straight to the arm's
endpoint, as an intruder on the arm's network would; the arm's `--report` then shows that
none of the refused commands ran. Every process is stopped at the end of its test.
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
from oos.security import Signer, new_key_file
from oos.security.provision import Credentials, make_credentials

NS = "oos/servicer1"
LEASE = 1000
SCENARIO = SCENARIOS / "exchange-plate-3x3.yaml"
UNLOCK = msgs.Unlock(a=("M1", "-x"), b=("M0", "+x"))
C = msgs.ReplyCode


@pytest.fixture
def creds(tmp_path: Path) -> Credentials:
    return make_credentials(tmp_path / "keys")


def ask(session: zenoh.Session, key: str, payload: bytes) -> msgs.Ack:
    """The arm's answer (an ordinary or error reply) as an Ack."""
    for reply in session.get(key, payload=payload, timeout=5):
        sample = reply.ok if reply.ok is not None else reply.err
        assert sample is not None
        return msgs.decode(sample.payload.to_bytes(), msgs.Ack)
    raise AssertionError(f"no reply on {key}")


def command(cid: str) -> msgs.ArmCommand:
    return msgs.ArmCommand(id=cid, deadline=time.time() + 60, step=UNLOCK)


def ran(report: Path) -> list[str]:
    """The ids of the commands the arm accepted, from its report (written at exit too)."""
    return [c["id"] for c in json.loads(report.read_text())["commands"]]


def test_an_arm_without_keys_refuses_to_start() -> None:
    argv = ["sim", "--scenario", str(SCENARIO)]
    code = f"import sys; from oos.cli.main import main; sys.exit(main({argv!r}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "--keys" in out.stderr and "--insecure" in out.stderr


def test_an_executive_without_an_onboard_arm_key_refuses_to_start(creds: Credentials) -> None:
    base = ["exec", "--scenario", str(SCENARIO), "--keys", str(creds.ground_keys)]
    for extra, said in [([], "--arm-key"), (["--arm-key", str(creds.operator_key)], "onboard")]:
        code = f"import sys; from oos.cli.main import main; sys.exit(main({[*base, *extra]!r}))"
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
        )
        assert out.returncode == 2 and said in out.stderr, out.stderr


def test_the_arm_refuses_what_it_cannot_verify_and_runs_none_of_it(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    port = free_port()
    # The arm knows the onboard key and, to show FORBIDDEN, the ground keys too.
    flags = [*creds.node_flags("sim"), "--keys", str(creds.ground_keys), "--listen", endpoint(port)]
    report = launch.sim(nodes, SCENARIO, tmp_path / "arm-report.json", *flags, lease_ms=LEASE)
    intruder = client_sessions.open(port, LEASE)
    assert wait_for(lambda: launch.alive(intruder, msgs.ARM_NODE, NS), 30), nodes.log("sim")
    cmd_key, stop_key = keys.arm_cmd("worker", NS), keys.arm_stop("worker", NS)
    state_key = keys.arm_state("worker", NS)

    unsigned = ask(intruder, cmd_key, msgs.encode(command("x1")))
    assert (unsigned.code, unsigned.id) == (C.UNAUTHENTICATED, "x1")
    for key, payload in [
        (stop_key, msgs.encode(msgs.ArmStop(id="s1"))),
        (state_key, msgs.encode(msgs.StateRequest(id="q1"))),
        (state_key, b""),
    ]:
        assert ask(intruder, key, payload).code == C.UNAUTHENTICATED, key

    stranger = tmp_path / "stranger.key.json"  # an onboard key the arm does not hold
    new_key_file(stranger, 101, "onboard")
    with Signer.from_key_file(stranger, tmp_path / "stranger.seq") as s:
        refused = ask(intruder, cmd_key, s.sign_bytes(command("x2"), NS))
    assert refused.code == C.UNAUTHENTICATED and "bad MAC" in refused.message

    with Signer.from_key_file(creds.onboard_key, tmp_path / "onboard.seq") as onboard:
        for_other = ask(intruder, cmd_key, onboard.sign_bytes(command("x3"), "oos/servicer2"))
        assert for_other.code == C.UNAUTHENTICATED  # signed for another namespace
        signed = onboard.sign_bytes(command("c1"), NS)
        assert ask(intruder, cmd_key, signed).code == C.OK
        replayed = ask(intruder, cmd_key, signed)  # the same bytes again
        assert (replayed.code, replayed.feedback) == (C.REPLAYED, None)
        assert "already accepted" in replayed.message
        again = ask(intruder, cmd_key, onboard.sign_bytes(command("c1"), NS))
        assert again.code == C.REPLAYED and again.feedback is not None  # its id: done before

    for role_key in (creds.operator_key, creds.observer_key):
        with Signer.from_key_file(role_key, tmp_path / f"{role_key.name}.seq") as s:
            forbidden = ask(intruder, cmd_key, s.sign_bytes(command(f"f-{role_key.stem}"), NS))
        assert forbidden.code == C.FORBIDDEN, forbidden.message

    nodes.stop("sim")
    assert ran(report) == ["c1"]


def test_a_goal_reaches_done_over_a_signed_arm_link(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    port = free_port()
    flags = ["--state-db", str(tmp_path / "exec.sqlite"), *creds.node_flags("exec")]
    launch.exec(nodes, SCENARIO, port, *flags, lease_ms=LEASE)
    sim_flags = [*creds.node_flags("sim"), "--connect", endpoint(port)]
    report = launch.sim(nodes, SCENARIO, tmp_path / "arm-report.json", *sim_flags, lease_ms=LEASE)
    ground = client_sessions.open(port, LEASE)
    with Signer.from_key_file(creds.operator_key, tmp_path / "operator.seq") as operator:
        up = wait_for(lambda: launch.arm_up(ground, NS, operator), 60)
        assert up, nodes.log("exec") + nodes.log("sim")
        goal = goal_message("g1")
        assert send(ground, NS, goal, signer=operator).code == C.OK, nodes.log("exec")

        def done() -> bool:
            st = launch.status(ground, NS, operator)
            return st is not None and st.state in (msgs.ExecState.DONE, msgs.ExecState.HOLDING_SAFE)

        assert wait_for(done, 120, interval=0.5), nodes.log("exec")
        final = launch.status(ground, NS, operator)
        assert final is not None and final.state == msgs.ExecState.DONE, (
            final,
            launch.tails(nodes),
        )
    nodes.stop("sim")
    assert len(ran(report)) == final.step_total
    assert "refused" not in nodes.log("sim")


def goal_message(goal_id: str) -> msgs.Goal:
    from oos.executive.scenario.goals import placement_message
    from oos.executive.scenario.loader import load_scenario

    sc = load_scenario(SCENARIO)
    return msgs.Goal(id=goal_id, placements=tuple(placement_message(g) for g in sc.goals))
