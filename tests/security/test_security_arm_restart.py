"""The arm's block ceilings over real processes: a `kill -9` of the arm, then a restart over
the same window file, refuses every sequence number the arm accepted before (and the rest
of their blocks); the executive starts a new block when the arm comes back, so its next
request is accepted. Every process is stopped at the end of its test.
"""

from __future__ import annotations

import json
import signal
import time
from functools import partial
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import Nodes, endpoint, free_port, wait_for
from oos.executive.node.arm_link import arm_seq_path
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import pose_message
from oos.ground.station import send
from oos.msgs import keys
from oos.security import SecurityAssociationDB, Signer, load_key_file
from oos.security.canonical import canonical_bytes
from oos.security.provision import Credentials, make_credentials
from oos.security.signer import as_object, sign
from oos.security.window import BLOCK

NS = "oos/servicer1"
LEASE = 1000
SCENARIO = SCENARIOS / "stack-10-move-3.yaml"
C = msgs.ReplyCode


@pytest.fixture
def creds(tmp_path: Path) -> Credentials:
    return make_credentials(tmp_path / "keys")


def ask(session: zenoh.Session, payload: bytes) -> msgs.Ack:
    """The arm's Ack to a command (an ordinary or error reply)."""
    for reply in session.get(keys.arm_cmd("worker", NS), payload=payload, timeout=5):
        sample = reply.ok if reply.ok is not None else reply.err
        assert sample is not None
        return msgs.decode(sample.payload.to_bytes(), msgs.Ack)
    raise AssertionError("no reply from the arm")


def stay(cid: str) -> msgs.ArmCommand:
    """Position the servicer where it already is: legal, instant at speed 0, repeatable."""
    pose = pose_message(load_scenario(SCENARIO).state.pose)
    return msgs.ArmCommand(id=cid, deadline=time.time() + 60, step=msgs.PositionServicer(pose=pose))


def _goal_sent(launch: Any, nodes: Nodes, ground: zenoh.Session, operator: Signer) -> msgs.Goal:
    """Once the arm is up, the scenario's goal, sent and accepted."""
    assert wait_for(lambda: launch.arm_up(ground, NS, operator), 60), launch.tails(nodes)
    sc = load_scenario(SCENARIO)
    goal = msgs.Goal(id="g1", placements=tuple(placement_message(g) for g in sc.goals))
    assert send(ground, NS, goal, signer=operator).code is C.OK, nodes.log("exec")
    return goal


def _ended(launch: Any, ground: zenoh.Session, operator: Signer) -> msgs.Status | None:
    """The executive's status once its goal is over: DONE, or holding safe."""
    st = launch.status(ground, NS, operator)
    done = st is not None and st.state in (msgs.ExecState.DONE, msgs.ExecState.HOLDING_SAFE)
    return st if done else None


def start_arm(nodes: Nodes, name: str, port: int, creds: Credentials, windows: Path) -> None:
    args = ["sim", "--scenario", str(SCENARIO), "--speed", "0", "--lease-ms", str(LEASE)]
    args += ["--listen", endpoint(port), "--sa-state", str(windows), *creds.node_flags("sim")]
    nodes.start(name, args)


def arm_alive(session: zenoh.Session) -> bool:
    got = session.liveliness().get(keys.alive(msgs.ARM_NODE, NS), timeout=1.0)
    return any(r.ok is not None for r in got)


def test_a_killed_arm_refuses_every_number_it_accepted_and_their_blocks(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any
) -> None:
    port, windows = free_port(), tmp_path / "arm" / "windows.sqlite"
    start_arm(nodes, "sim", port, creds, windows)
    session = client_sessions.open(port, LEASE)
    assert wait_for(lambda: arm_alive(session), 30), nodes.log("sim")
    feedback = session.declare_subscriber(keys.arm_feedback("worker", NS))
    accepted: list[bytes] = []
    with Signer.from_key_file(creds.onboard_key, tmp_path / "seq.sqlite", clock=None,
                              reserve=BLOCK) as signer:  # fmt: skip
        for i in range(6):
            if i == 3:
                signer.new_block()  # numbers 1..3, then BLOCK+1..BLOCK+3: two blocks used
            payload = signer.sign_bytes(stay(f"c{i}"), NS)
            assert ask(session, payload).code is C.OK, nodes.log("sim")
            accepted.append(payload)
            while not msgs.decode(feedback.recv().payload.to_bytes(), msgs.ArmFeedback).terminal:
                pass
        unseen = signer.sign_bytes(stay("unseen"), NS)  # BLOCK+4: never sent before the kill
        nodes.stop("sim", signal.SIGKILL)
        assert wait_for(lambda: not arm_alive(session), 30)  # its token seen gone first

        start_arm(nodes, "sim-again", port, creds, windows)
        assert wait_for(lambda: arm_alive(session), 30), nodes.log("sim-again")
        for payload in [*accepted, unseen]:
            again = ask(session, payload)
            assert (again.code, again.feedback) == (C.REPLAYED, None), again
        signer.new_block()  # what the executive does when the arm comes back
        fresh = signer.sign_bytes(stay("fresh"), NS)
        assert json.loads(fresh)["auth"]["seq"] == 2 * BLOCK + 1  # the third block's first
        assert ask(session, fresh).code is C.OK, nodes.log("sim-again")


def test_the_executive_goes_on_after_the_arm_crashed_and_came_back(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    """The arm dies (no clean shutdown) right after accepting its fourth command and is
    started again over the same files; the executive's next requests are all accepted."""
    port, windows, saved = free_port(), tmp_path / "arm" / "windows.sqlite", tmp_path / "arm.json"
    flags = ["--state-db", str(tmp_path / "exec.sqlite"), *creds.node_flags("exec")]
    launch.exec(nodes, SCENARIO, port, *flags, lease_ms=LEASE)
    arm = ["--connect", endpoint(port), "--sa-state", str(windows), "--state-file", str(saved)]
    arm += creds.node_flags("sim")
    launch.sim(nodes, SCENARIO, tmp_path / "report.json", *arm, "--crash-at", "4", lease_ms=LEASE)
    ground = client_sessions.open(port, LEASE)
    with Signer.from_key_file(creds.operator_key, tmp_path / "operator.seq") as operator:
        _goal_sent(launch, nodes, ground, operator)
        assert nodes.children["sim"].wait(timeout=60) == 17, nodes.log("sim")  # the crash

        args = ["sim", "--scenario", str(SCENARIO), "--speed", "0", "--lease-ms", str(LEASE)]
        nodes.start("sim-again", [*args, *arm, "--report", str(tmp_path / "report.json")])

        ended = partial(_ended, launch, ground, operator)
        assert wait_for(lambda: ended() is not None, 120, interval=0.5), launch.tails(nodes)
        final = ended()
        assert final is not None and final.state is msgs.ExecState.DONE, (
            final,
            nodes.log("exec")[-3000:],
            nodes.log("sim-again")[-3000:],
        )
    assert "refused" not in nodes.log("sim-again"), nodes.log("sim-again")


def test_a_replayed_number_moves_the_executive_to_a_new_block(
    tmp_path: Path, creds: Credentials, nodes: Nodes, client_sessions: Any, launch: Any
) -> None:
    """The arm burnt the executive's next block in a restart the executive never saw: the
    first request is REPLAYED, and the executive's next one (after a hold and a new goal,
    if it held) is accepted."""
    state_db, windows = tmp_path / "exec.sqlite", tmp_path / "arm" / "windows.sqlite"
    last = 3 * 10**15  # ahead of the clock floor (microseconds): the next block is last+1..
    with Signer(load_key_file(creds.onboard_key), arm_seq_path(creds.onboard_key, state_db),
                reserve=BLOCK) as executive:  # fmt: skip
        executive.advance_to(last)
    with SecurityAssociationDB.from_files([creds.onboard_keys], windows, block=BLOCK) as arm:
        command = as_object(stay("before"))
        burnt = canonical_bytes(sign(command, load_key_file(creds.onboard_key), NS, last + 1))
        assert arm.verify(burnt, NS).ok  # ceiling last + BLOCK
    port = free_port()
    launch.exec(nodes, SCENARIO, port, "--state-db", str(state_db), *creds.node_flags("exec"),
                lease_ms=LEASE)  # fmt: skip
    arm_flags = ["--connect", endpoint(port), "--sa-state", str(windows), *creds.node_flags("sim")]
    launch.sim(nodes, SCENARIO, tmp_path / "report.json", *arm_flags, lease_ms=LEASE)
    ground = client_sessions.open(port, LEASE)
    with Signer.from_key_file(creds.operator_key, tmp_path / "operator.seq") as operator:
        goal = _goal_sent(launch, nodes, ground, operator)

        ended = partial(_ended, launch, ground, operator)
        assert wait_for(lambda: ended() is not None, 120, interval=0.5), launch.tails(nodes)
        final = ended()
        if final is not None and final.state is msgs.ExecState.HOLDING_SAFE:
            assert "REPLAYED" in final.detail, final
            again = msgs.Goal(id="g2", placements=goal.placements)  # what takes it on
            assert send(ground, NS, again, signer=operator).code is C.OK, nodes.log("exec")
            assert wait_for(
                lambda: (s := ended()) is not None and s.state is msgs.ExecState.DONE, 120, 0.5
            ), launch.tails(nodes)
    assert "REPLAYED" in nodes.log("sim")  # the burnt number was refused
    assert "new block" in nodes.log("exec")
