"""The executive, the arm stub and the link simulator as separate processes over real Zenoh.

Each test starts its own nodes on free loopback ports (short leases, a fast arm), talks to
the executive as a ground station would, and stops every process at the end, however the
test ends.
"""

from __future__ import annotations

import json
import os
import signal
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
import zenoh

from oos import msgs
from oos.data import ARMS, SCENARIOS
from oos.deploy.processes import Nodes, endpoint, free_port, running_nodes, wait_for
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.ground.station import send
from oos.ground.watcher import GroundWatcher
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.security import Signer
from oos.security.provision import Credentials
from oos.sim.link_cli import link_args

NS = "oos/servicer1"
LEASE = 500
EXCHANGE = SCENARIOS / "exchange-plate-3x3.yaml"
STACK = SCENARIOS / "stack-10-move-3.yaml"
CREDENTIALS_ENV = "OOS_TEST_CREDENTIALS"
"""Where `cache_env` says the session's credentials are (harmless in a child's environment)."""


@pytest.fixture(scope="module")
def cache_env(tmp_path_factory: pytest.TempPathFactory, credentials: Credentials) -> dict[str, str]:
    """A workspace cache built once, shared by every child process; and where the session's
    credentials are (`start_exec` and `start_sim` take the nodes' flags from them)."""
    from oos import kin_core
    from oos.kin_core import workspace

    cache = tmp_path_factory.mktemp("cache")
    workspace.load_or_build(kin_core.load_arm(ARMS / "lwr4.yaml"), cache / "workspace.sqlite")
    return {"OOS_CACHE_DIR": str(cache), CREDENTIALS_ENV: str(credentials.root)}


def creds_of(env: dict[str, str]) -> Credentials:
    """The credentials `cache_env` points at."""
    return Credentials(Path(env[CREDENTIALS_ENV]))


@dataclass
class Station:
    """A ground station session (connected to `port`) that collects telemetry."""

    session: zenoh.Session
    sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]]
    watcher: GroundWatcher
    token: zenoh.LivelinessToken  # held: the executive buffers telemetry while it is gone
    signer: Signer

    def send(self, tc: msgs.Telecommand, timeout: float = 10.0) -> msgs.Ack:
        """A telecommand signed with the operator key, and the executive's reply."""
        return send(self.session, NS, tc, timeout, self.signer)

    def drain(self) -> None:
        while (s := self.sub.try_recv()) is not None:
            self.watcher.take(str(s.key_expr), s.payload.to_bytes())

    def until(self, predicate: object, timeout: float) -> bool:
        assert callable(predicate)
        return wait_for(lambda: (self.drain(), predicate())[1], timeout)

    def state(self) -> str | None:
        return None if self.watcher.status is None else str(self.watcher.status.state)

    def raw_tc(self, payload: bytes) -> msgs.Ack:
        for reply in self.session.get(keys.tc(NS), payload=payload, timeout=10):
            if reply.ok is not None:
                return msgs.decode(reply.ok.payload.to_bytes(), msgs.Ack)
        raise AssertionError("no reply to the telecommand")


@pytest.fixture
def station_at(credentials: Credentials, tmp_path: Path) -> Iterator[object]:
    opened: list[zenoh.Session] = []
    signer = Signer.from_key_file(credentials.operator_key, tmp_path / "operator.seq.sqlite")

    def open_at(port: int) -> Station:
        session = zenoh.open(session_config(connect=[endpoint(port)], lease_ms=LEASE))
        opened.append(session)
        # Subscribe before announcing: the executive flushes its buffer when it sees the
        # token, and the subscription must already be known to it by then.
        sub = session.declare_subscriber(keys.all_tm(NS))
        token = session.liveliness().declare_token(keys.alive("ground", NS))
        return Station(session, sub, GroundWatcher(), token, signer)

    yield open_at
    for s in opened:
        s.close()
    signer.close()


def goal(path: Path, goal_id: str = "g1") -> msgs.Goal:
    sc = load_scenario(path)
    placements = tuple(placement_message(g) for g in sc.goals)
    return msgs.Goal(id=goal_id, placements=placements)


def start_exec(
    nodes: Nodes, port: int, scenario: Path, env: dict[str, str], db: Path, name: str = "exec"
) -> None:
    nodes.start(
        name,
        [
            "exec",
            "--scenario",
            str(scenario),
            "--listen",
            endpoint(port),
            "--state-db",
            str(db),
            "--lease-ms",
            str(LEASE),
            "--step-timeout",
            "10",
            *creds_of(env).node_flags("exec"),
        ],
        env,
    )


def start_sim(
    nodes: Nodes,
    port: int,
    scenario: Path,
    env: dict[str, str],
    report: Path,
    *extra: str,
    speed: float = 20,
) -> None:
    """The arm stub, connected to the executive at `port`, fast unless told otherwise."""
    args = ["--scenario", str(scenario), "--connect", endpoint(port), "--speed", str(speed)]
    args += ["--lease-ms", str(LEASE), "--report", str(report), *extra]
    nodes.start("sim", ["sim", *args, *creds_of(env).node_flags("sim")], env)


def arm_up(st: Station) -> bool:
    return (
        st.watcher.status is not None
        and st.watcher.status.links.get("arm-worker") == msgs.LinkState.UP
    )


def final_report(path: Path) -> dict[str, object]:
    data: dict[str, object] = json.loads(path.read_text())
    return data


def truth_equals_model(st: Station, report: dict[str, object]) -> bool:
    world = report["world"]
    assert isinstance(world, dict)
    model = msgs.encode(st.watcher.worlds[-1].world.modules) if st.watcher.worlds else b""
    import msgspec

    return model == msgspec.json.encode(msgspec.convert(world, msgs.WorldSnapshot).modules)


def test_goal_reached_truth_equals_model_and_no_invariant_broken(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port = free_port()
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, EXCHANGE, cache_env, tmp_path / "exec.sqlite")
        start_sim(nodes, port, EXCHANGE, cache_env, tmp_path / "report.json")
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60), nodes.log("exec") + nodes.log("sim")
        assert st.send(goal(EXCHANGE)).code == msgs.ReplyCode.OK
        assert st.until(st.watcher.finished, 90), nodes.log("exec")
        assert st.state() == "done"
        assert st.until(lambda: st.watcher.worlds and not st.watcher.gaps(), 5)
    report = final_report(tmp_path / "report.json")
    assert report["violations"] == []
    assert truth_equals_model(st, report)


def test_injected_failure_replans_and_reaches_the_goal(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port = free_port()
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, STACK, cache_env, tmp_path / "exec.sqlite")
        start_sim(
            nodes, port, STACK, cache_env, tmp_path / "report.json", "--fail", "3:EXECUTION_ERROR"
        )
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert st.send(goal(STACK)).code == msgs.ReplyCode.OK
        assert st.until(st.watcher.finished, 90), nodes.log("exec")
    kinds = [e.kind for e in st.watcher.events]
    assert "step_failed" in kinds and "replan" in kinds
    assert st.state() == "done" and st.watcher.status is not None and st.watcher.status.replans >= 1
    assert truth_equals_model(st, final_report(tmp_path / "report.json"))


def test_arm_link_drop_waits_then_completes(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port = free_port()
    states: list[str] = []
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, STACK, cache_env, tmp_path / "exec.sqlite")
        start_sim(nodes, port, STACK, cache_env, tmp_path / "report.json", "--drop-link", "4:3")
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert st.send(goal(STACK)).code == msgs.ReplyCode.OK

        def seen_all() -> bool:
            if st.watcher.status is not None:
                states.append(str(st.watcher.status.state))
            return st.watcher.finished()

        assert st.until(seen_all, 90), nodes.log("exec") + nodes.log("sim")
    assert "waiting_link" in states
    assert st.state() == "done"
    assert truth_equals_model(st, final_report(tmp_path / "report.json"))


def test_killed_executive_resumes_without_repeating_or_skipping(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port = free_port()
    db = tmp_path / "exec.sqlite"
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, STACK, cache_env, db)
        start_sim(nodes, port, STACK, cache_env, tmp_path / "report.json")
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert st.send(goal(STACK)).code == msgs.ReplyCode.OK
        assert st.until(
            lambda: st.watcher.status is not None and st.watcher.status.step_index >= 6, 60
        )
        child = nodes.children["exec"]
        os.killpg(child.pid, signal.SIGKILL)  # no goodbye: the state file is all that is left
        child.wait(10)
        nodes.children.pop("exec")
        st.session.close()  # one ground station: buffered telemetry goes to the one there is
        st2 = station_at(port)  # listening before the new executive says anything
        start_exec(nodes, port, STACK, cache_env, db, name="exec2")
        assert st2.until(st2.watcher.finished, 90), nodes.log("exec2")
    assert st2.state() == "done"
    report = final_report(tmp_path / "report.json")
    executed = report["executed"]
    assert isinstance(executed, list)
    assert len(executed) == len(set(executed))  # nothing ran twice
    assert "resumed_after_restart" in [e.kind for e in st2.watcher.events]
    assert truth_equals_model(st2, report)


def test_ground_blackout_loses_no_telemetry(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port, link_port = free_port(), free_port()
    schedule = tmp_path / "contact.yaml"
    schedule.write_text(yaml.safe_dump({"blackouts": [{"start": 8.0, "duration": 3.0}]}))
    with running_nodes(tmp_path / "logs") as nodes:
        nodes.start("link", link_args(link_port, port, schedule))
        start_exec(nodes, port, STACK, cache_env, tmp_path / "exec.sqlite")
        start_sim(nodes, port, STACK, cache_env, tmp_path / "report.json", speed=1.5)
        ground = station_at(link_port)  # the only ground station, behind the link
        assert ground.until(lambda: arm_up(ground), 60), nodes.log("exec") + nodes.log("link")
        assert ground.send(goal(STACK)).code == msgs.ReplyCode.OK
        assert ground.until(ground.watcher.finished, 90), nodes.log("exec") + nodes.log("link")
        assert ground.until(lambda: not ground.watcher.gaps(), 10)
    kinds = [e.message for e in ground.watcher.events if e.kind == "link_lost"]
    assert any(k.startswith("ground") for k in kinds)  # the blackout really happened
    first = min(ground.watcher.seen)
    assert ground.watcher.gaps() == []
    assert max(ground.watcher.seen) - first + 1 == len(ground.watcher.seen)


def test_bad_telecommands_get_codes_and_the_executive_keeps_serving(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    assert callable(station_at)
    port = free_port()
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, STACK, cache_env, tmp_path / "exec.sqlite")
        st = station_at(port)
        assert st.until(lambda: st.watcher.status is not None, 60), nodes.log("exec")
        C = msgs.ReplyCode
        assert st.raw_tc(b"not json").code == C.FORMAT_ERROR
        launch = {"schema": "oos.tc/2", "kind": "launch", "id": "x"}
        assert st.raw_tc(st.signer.sign_bytes(launch, NS)).code == C.FORBIDDEN  # no role grants it
        placement = {"module": "M9", "cell": [1, 2, 3], "orientation": [45, 0, 0]}
        bad_angle = {"schema": "oos.tc/2", "kind": "goal", "id": "g", "placements": [placement]}
        assert st.raw_tc(st.signer.sign_bytes(bad_angle, NS)).code == C.VALIDATION_ERROR
        unknown = msgs.Goal(id="g2", placements=(msgs.Placement(module="M42", cell=(5, 5, 5)),))
        ack = st.send(unknown)
        assert ack.code == C.VALIDATION_ERROR and "M42" in ack.message
        assert st.send(msgs.Resume(id="r1")).code == C.INFEASIBLE
        # Still serving: a good goal is accepted (no arm: it waits for the link).
        assert st.send(goal(STACK, "g3")).code == C.OK
        assert st.until(lambda: st.state() == "waiting_link", 10)
        assert nodes.children["exec"].poll() is None


@pytest.mark.soak
@pytest.mark.parametrize("seed", range(8))
def test_soak_random_faults_still_reach_the_goal(
    tmp_path: Path, cache_env: dict[str, str], station_at: object, seed: int
) -> None:
    """`make soak`: the exchange under a random mix of failed commands, link drops, delayed
    and duplicated feedback; the goal is reached and the truth equals the model."""
    import random

    assert callable(station_at)
    rng = random.Random(seed)
    faults = ["--fail", f"{rng.randint(2, 12)}:EXECUTION_ERROR"]
    if rng.random() < 0.5:
        faults += ["--drop-link", f"{rng.randint(3, 15)}:{rng.choice([1, 2])}"]
    if rng.random() < 0.5:
        faults += ["--duplicate-feedback"]
    if rng.random() < 0.3:
        faults += ["--feedback-delay", "0.2"]
    port = free_port()
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, EXCHANGE, cache_env, tmp_path / "exec.sqlite")
        start_sim(nodes, port, EXCHANGE, cache_env, tmp_path / "report.json", *faults)
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert st.send(goal(EXCHANGE)).code == msgs.ReplyCode.OK
        assert st.until(st.watcher.finished, 180), f"{faults}\n" + nodes.log("exec")
    assert st.state() == "done", faults
    report = final_report(tmp_path / "report.json")
    assert report["violations"] == []
    executed = report["executed"]
    assert isinstance(executed, list) and len(executed) == len(set(executed))
    assert truth_equals_model(st, report)


def test_pause_resume_abort_and_the_ground_cli(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    """The ground station commands through the `oos ground` CLI, as a person would use it."""
    from oos.cli.main import main

    assert callable(station_at)
    port = free_port()
    goal_file = tmp_path / "goal.yaml"
    doc = yaml.safe_load(STACK.read_text())
    goal_file.write_text(yaml.safe_dump({"goal": doc["goal"]}))
    flags = ["--connect", endpoint(port), "--lease-ms", str(LEASE)]
    flags += creds_of(cache_env).node_flags("ground")
    with running_nodes(tmp_path / "logs") as nodes:
        start_exec(nodes, port, STACK, cache_env, tmp_path / "exec.sqlite")
        start_sim(nodes, port, STACK, cache_env, tmp_path / "report.json", speed=2)
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert main(["ground", "submit", str(goal_file), "--id", "g7", *flags]) == 0
        assert main(["ground", "submit", str(goal_file), "--id", "g8", *flags]) == 2  # BUSY
        assert main(["ground", "pause", *flags]) == 0
        assert st.until(lambda: st.state() == "paused", 10)
        index = st.watcher.status.step_index if st.watcher.status else -1
        time.sleep(1.5)
        st.drain()
        assert st.watcher.status is not None and st.watcher.status.step_index <= index + 1
        assert main(["ground", "resume", *flags]) == 0
        assert st.until(lambda: st.state() == "executing", 10)
        assert main(["ground", "status", *flags]) == 0
        assert main(["ground", "abort", *flags]) == 0
        assert st.until(lambda: st.state() == "aborted", 10)
        assert main(["ground", "abort", *flags]) == 3  # nothing left to abort: INFEASIBLE
        bad = tmp_path / "bad.yaml"
        bad.write_text("goal: [{module: M9}]")
        assert main(["ground", "submit", str(bad), *flags]) == 2


def test_ground_fetches_the_onboard_log(
    tmp_path: Path, cache_env: dict[str, str], station_at: object
) -> None:
    """`oos exec --record` + `oos ground fetch-log`: the recording so far reaches the ground."""
    from oos.cli.main import main
    from oos.executive.recording.mcap_log import TruncatedLog, read_log

    assert callable(station_at)
    port = free_port()
    with running_nodes(tmp_path / "logs") as nodes:
        nodes.start(
            "exec",
            [
                "exec",
                "--scenario",
                str(STACK),
                "--listen",
                endpoint(port),
                "--lease-ms",
                str(LEASE),
                "--record",
                str(tmp_path / "onboard.mcap"),
                "--windows",
                str(tmp_path / "tc-windows.sqlite"),
                *creds_of(cache_env).node_flags("exec"),
            ],
            cache_env,
        )
        start_sim(nodes, port, STACK, cache_env, tmp_path / "report.json")
        st = station_at(port)
        assert st.until(lambda: arm_up(st), 60)
        assert st.send(goal(STACK)).code == msgs.ReplyCode.OK
        assert st.until(st.watcher.finished, 90)
        out = tmp_path / "fetched.mcap"
        signed = creds_of(cache_env).node_flags("ground")
        assert (
            main(["ground", "fetch-log", "--out", str(out), "--connect", endpoint(port), *signed])
            == 0
        )
    topics = []
    with pytest.raises(TruncatedLog):  # still being written: no summary yet, all records readable
        for r in read_log(out):
            topics.append(r.topic)
    assert "exec/in/tc" in topics and any(t.endswith("arm/worker/cmd") for t in topics)


WEBSOCKET_HANDSHAKE = (
    b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
    b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
    b"Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
)


def test_watch_serves_foxglove_over_websocket(tmp_path: Path) -> None:
    """`oos ground watch --foxglove`: a Foxglove WebSocket server answers the handshake."""
    import socket
    import subprocess
    import sys

    port = free_port()
    child = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "oos",
            "ground",
            "watch",
            "--foxglove",
            "--foxglove-port",
            str(port),
            "--timeout",
            "8",
            "--connect",
            endpoint(free_port()),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:

        def handshake() -> bytes:
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1) as s:
                    s.sendall(WEBSOCKET_HANDSHAKE)
                    return s.recv(64)
            except OSError:
                return b""

        assert wait_for(lambda: handshake().startswith(b"HTTP/1.1 101"), 15)
    finally:
        child.kill()
        child.wait(10)
