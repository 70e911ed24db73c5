"""Fixtures for the arm stub and link tests: real processes, real Zenoh sessions.

Every process started here is killed in the fixture's finally, every wait has a timeout,
and every endpoint is a free loopback port, so the tests can run in parallel with other
Zenoh users on the machine. The workspace model is built once per test session into a
pytest temporary `OOS_CACHE_DIR` that every stub process shares.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import kin_core, msgs
from oos.data import ARMS, SCENARIOS
from oos.deploy import processes
from oos.deploy.processes import free_port
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.motion import motion_for
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import step_message
from oos.executive.scenario.loader import load_scenario
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.sim.link_cli import link_args

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = SCENARIOS / "stack-10-move-1.yaml"
NS = "oos/simtest"
LEASE_MS = 500


def wait_for(cond: Callable[[], bool], timeout: float, what: str) -> None:
    """Poll `cond` every 20 ms until it holds; fail the test after `timeout` s."""
    if not processes.wait_for(cond, timeout, 0.02):
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="session")
def sim_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment of stub processes: a shared cache with the workspace already built."""
    cache = tmp_path_factory.mktemp("oos-cache")
    env = dict(os.environ, OOS_CACHE_DIR=str(cache), PYTHONUNBUFFERED="1")
    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    kin_core.workspace.load_or_build(arm, cache / "workspace.sqlite")
    return env


@pytest.fixture(scope="session")
def plan_steps(sim_env: dict[str, str]) -> list[msgs.Step]:
    """A real plan for stack-10-move-1 (M9 to the other end), as wire steps."""
    sc = load_scenario(SCENARIO)
    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    model, _ = kin_core.workspace.load_or_build(
        arm, Path(sim_env["OOS_CACHE_DIR"]) / "workspace.sqlite"
    )
    kin = ArmKinematics(arm, model)
    out = plan_goals(sc.state, sc.goals, kin, motion=motion_for(kin))
    assert out.steps is not None, out.failure
    return [step_message(s) for s in out.steps]


@dataclass
class Sim:
    """A running stub process and a client session connected to it."""

    proc: subprocess.Popen[bytes]
    session: zenoh.Session
    endpoint: str
    report: Path

    def command(self, cid: str, step: msgs.Step, deadline: float | None = None) -> msgs.Ack:
        """Send one ArmCommand and decode the Ack."""
        cmd = msgs.ArmCommand(id=cid, deadline=deadline or time.time() + 30, step=step)
        return self.raw_command(msgs.encode(cmd))

    def raw_command(self, payload: bytes) -> msgs.Ack:
        """Send any bytes on the cmd key; the one reply decoded as an Ack."""
        replies = list(self.session.get(keys.arm_cmd("worker", NS), payload=payload, timeout=5))
        assert len(replies) == 1 and replies[0].ok is not None, "expected one ok reply"
        return msgs.decode(replies[0].ok.payload.to_bytes(), msgs.Ack)

    def state(self) -> msgs.StateReply:
        """The stub's ground truth."""
        req = msgs.encode(msgs.StateRequest(id="q"))
        replies = list(self.session.get(keys.arm_state("worker", NS), payload=req, timeout=5))
        assert len(replies) == 1 and replies[0].ok is not None
        return msgs.decode(replies[0].ok.payload.to_bytes(), msgs.StateReply)

    def alive(self) -> bool:
        """Whether the stub's liveliness token is there now."""
        got = list(self.session.liveliness().get(keys.alive("arm-worker", NS), timeout=1))
        return any(r.ok is not None for r in got)

    def wait_idle(self, timeout: float = 10) -> msgs.StateReply:
        """Poll the state until no command runs; the last state."""
        last: list[msgs.StateReply] = []

        def idle() -> bool:
            last[:] = [self.state()]
            return last[0].busy is None

        wait_for(idle, timeout, "the arm to be idle")
        return last[0]


def _stop(proc: subprocess.Popen[bytes] | subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


@pytest.fixture
def start_sim(sim_env: dict[str, str], tmp_path: Path) -> Iterator[Callable[..., Sim]]:
    """Factory: start a stub (extra CLI flags as arguments) and a client session for it.

    By default the client listens and the stub connects; `stub_listens=True` swaps them
    (the client's session must then reconnect by itself after an injected link drop). The
    client sends unsigned requests, so the stub runs `--insecure` unless the flags give
    `--keys` (the arm's verification is tested in tests/security)."""
    started: list[tuple[subprocess.Popen[bytes], zenoh.Session]] = []

    def start(*flags: str, speed: str = "0", stub_listens: bool = False) -> Sim:
        endpoint = processes.endpoint(free_port())
        mine, theirs = ("connect", "--listen") if stub_listens else ("listen", "--connect")
        session = zenoh.open(session_config(**{mine: [endpoint]}, lease_ms=LEASE_MS))
        report = tmp_path / f"report-{len(started)}.json"
        argv = ["--scenario", str(SCENARIO), "--speed", speed, "--servicer", "simtest",
                theirs, endpoint, "--lease-ms", str(LEASE_MS), "--report", str(report),
                *flags, *([] if "--keys" in flags else ["--insecure"])]  # fmt: skip
        code = f"import sys; from oos.sim.arm_node import sim_main; sys.exit(sim_main({argv!r}))"
        proc = subprocess.Popen([sys.executable, "-c", code], env=sim_env, cwd=ROOT)
        started.append((proc, session))
        sim = Sim(proc, session, endpoint, report)
        wait_for(sim.alive, 20, "the stub's liveliness token")
        return sim

    try:
        yield start
    finally:
        for proc, session in started:
            _stop(proc)
            session.close()


class FeedbackLog:
    """Every ArmFeedback received, from a subscriber's channel drained in a thread."""

    def __init__(self, session: zenoh.Session) -> None:
        import threading

        self.items: list[msgs.ArmFeedback] = []
        self._sub = session.declare_subscriber(keys.arm_feedback("worker", NS))
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        for sample in self._sub:
            self.items.append(msgs.decode(sample.payload.to_bytes(), msgs.ArmFeedback))

    def of(self, cid: str) -> list[msgs.ArmFeedback]:
        """Feedback of one command, in arrival order."""
        return [f for f in self.items if f.id == cid]

    def terminal(self, cid: str, timeout: float = 10) -> msgs.ArmFeedback:
        """Wait for the terminal feedback of `cid`."""
        wait_for(lambda: any(f.terminal for f in self.of(cid)), timeout, f"feedback of {cid}")
        return next(f for f in self.of(cid) if f.terminal)


@pytest.fixture
def feedback_log() -> Callable[[Sim], FeedbackLog]:
    """Factory: a feedback subscriber on a stub's client session."""

    def make(sim: Sim) -> FeedbackLog:
        return FeedbackLog(sim.session)

    return make


@pytest.fixture
def start_relay() -> Iterator[Callable[[int, int, Path], list[str]]]:
    """Factory: start an `oos link` relay (ground side port, onboard port, schedule file)
    and return its log lines as they come; returns once the relay has started (its clock
    runs from there). Every relay is stopped at the end of the test."""
    relays: list[tuple[subprocess.Popen[str], threading.Thread]] = []

    def start(listen: int, target_port: int, schedule: Path) -> list[str]:
        argv = link_args(listen, target_port, schedule)[1:]
        code = f"import sys; from oos.sim.link_cli import link_main; sys.exit(link_main({argv!r}))"
        relay = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        lines: list[str] = []
        reader = threading.Thread(target=lambda: lines.extend(relay.stdout or ()), daemon=True)
        reader.start()
        relays.append((relay, reader))
        wait_for(lambda: bool(lines), 10, "the relay to start")
        return lines

    try:
        yield start
    finally:
        for relay, reader in relays:
            _stop(relay)
            reader.join(timeout=5)
            if relay.stdout is not None:
                relay.stdout.close()


def as_builtins(x: Any) -> Any:
    """Plain JSON-like data of a message, to compare worlds."""
    import msgspec

    return msgspec.to_builtins(x)


@pytest.fixture
def helpers() -> Any:
    """The module-level helpers (wait_for, free_port, ...) for tests that cannot import."""
    import types

    return types.SimpleNamespace(
        wait_for=wait_for,
        free_port=free_port,
        as_builtins=as_builtins,
        scenario=SCENARIO,
        ns=NS,
        lease_ms=LEASE_MS,
        root=ROOT,
    )
