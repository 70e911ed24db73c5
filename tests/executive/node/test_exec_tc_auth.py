"""Signed telecommands against a real `oos exec` process over Zenoh: every refusal with its
code, the window kept across a kill -9, roles, and `--insecure`.

One executive serves most checks (they use sequence numbers far apart, so each check sees
the window it expects); the commands are pause/resume/abort of an idle executive, whose
answers from the core (INFEASIBLE, ...) show that authentication let them through.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import Nodes, endpoint, free_port, running_nodes, wait_for
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.security import SecurityAssociation, as_object, canonical_bytes, load_key_file, sign
from oos.security.keys import new_key_file
from oos.security.provision import Credentials

NS = keys.DEFAULT_NS
LEASE = 500
SCENARIO = SCENARIOS / "stack-10-move-1.yaml"
C = msgs.ReplyCode


@pytest.fixture(scope="module")
def retired_keys(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory with one operator key (SPI 3) that retired an hour ago."""
    d = tmp_path_factory.mktemp("retired")
    new_key_file(d / "old.key.json", 3, "operator", "old", retire_at=time.time() - 3600)
    return d


class Ground:
    """A bare Zenoh session to the executive that sends whatever bytes it is given."""

    def __init__(self, port: int) -> None:
        self.session = zenoh.open(session_config(connect=[endpoint(port)], lease_ms=LEASE))

    def tc(self, payload: bytes) -> msgs.Ack:
        for reply in self.session.get(keys.tc(NS), payload=payload, timeout=10):
            if reply.ok is not None:
                return msgs.decode(reply.ok.payload.to_bytes(), msgs.Ack)
        raise AssertionError("no reply to the telecommand")

    def query(self, key: str, payload: bytes) -> tuple[bool, bytes]:
        """(answered ok, the reply's bytes) of a query on `key`."""
        for reply in self.session.get(key, payload=payload, timeout=10):
            if reply.ok is not None:
                return True, reply.ok.payload.to_bytes()
            if reply.err is not None:
                return False, reply.err.payload.to_bytes()
        raise AssertionError(f"no reply on {key}")


def signed(command: dict[str, Any] | msgs.Message, sa: SecurityAssociation, seq: int,
           ns: str = NS) -> bytes:  # fmt: skip
    """The wire bytes of `command` signed with `sa` at sequence number `seq` for `ns`."""
    obj = as_object(command) if isinstance(command, msgs.Message) else command
    return canonical_bytes(sign(obj, sa, ns, seq))


def start(launch: Any, nodes: Nodes, name: str, port: int, *flags: str) -> Ground:
    """An executive `name` on `port` (`launch.exec`), and a ground session once it is up."""
    launch.exec(nodes, SCENARIO, port, *flags, lease_ms=LEASE, name=name)
    ground = Ground(port)
    assert wait_for(lambda: launch.alive(ground.session, "executive", NS), 60), nodes.log(name)
    return ground


def test_signed_telecommands_windows_roles_and_a_restart(
    tmp_path: Path, launch: Any, credentials: Credentials, retired_keys: Path
) -> None:
    operator = load_key_file(credentials.operator_key)
    observer = load_key_file(credentials.observer_key)
    retired = load_key_file(retired_keys / "old.key.json")
    port = free_port()
    flags = ["--state-db", str(tmp_path / "exec.sqlite"), "--record", str(tmp_path / "r.mcap"),
             *credentials.node_flags("exec"), "--keys", str(retired_keys)]  # fmt: skip
    base = 1000
    with running_nodes(tmp_path / "logs") as nodes:
        g = start(launch, nodes, "exec", port, *flags)

        unsigned = g.tc(msgs.encode(msgs.Pause(schema="oos.tc/1", id="u1")))
        assert unsigned.code == C.UNAUTHENTICATED and unsigned.id == "u1"
        assert "oos.tc/2" in unsigned.message and "signed" in unsigned.message
        no_auth = g.tc(canonical_bytes(as_object(msgs.Pause(id="u2"))))
        assert no_auth.code == C.UNAUTHENTICATED

        first = signed(msgs.Resume(id="r1"), operator, base + 100)
        assert g.tc(first).code == C.INFEASIBLE  # authenticated: the core's own answer
        again = g.tc(first)
        assert again.code == C.REPLAYED and "already accepted" in again.message

        # Reordered within the window: each accepted once, then refused.
        for seq in (base + 110, base + 104, base + 107):
            assert g.tc(signed(msgs.Pause(id=f"p{seq}"), operator, seq)).code == C.INFEASIBLE
        assert g.tc(signed(msgs.Pause(id="p104b"), operator, base + 104)).code == C.REPLAYED
        below = g.tc(signed(msgs.Pause(id="old"), operator, base + 10))
        assert below.code == C.REPLAYED and "below the window" in below.message

        elsewhere = g.tc(signed(msgs.Pause(id="x1"), operator, base + 120, "oos/servicer2"))
        assert elsewhere.code == C.UNAUTHENTICATED and "bad MAC" in elsewhere.message
        old = g.tc(signed(msgs.Pause(id="x2"), retired, base + 121))
        assert old.code == C.UNAUTHENTICATED and "retired" in old.message
        tampered = bytearray(signed(msgs.Pause(id="x3"), operator, base + 122))
        tampered[tampered.index(b"x3")] = ord("y")
        assert g.tc(bytes(tampered)).code == C.UNAUTHENTICATED

        abort = g.tc(signed(msgs.Abort(id="a1"), observer, base + 200))
        assert abort.code == C.FORBIDDEN and "observer" in abort.message
        ok, status = g.query(keys.exec_status(NS), signed(
            msgs.Query(kind="status", id="s1"), observer, base + 201))  # fmt: skip
        assert ok and msgs.decode(status, msgs.Status).state == msgs.ExecState.IDLE
        ok, log = g.query(keys.exec_log(NS), signed(
            msgs.Query(kind="fetch-log", id="l1"), observer, base + 202))  # fmt: skip
        assert ok and log.startswith(b"\x89MCAP")
        ok, refusal = g.query(keys.exec_status(NS), b"")
        assert not ok and msgs.decode(refusal, msgs.Ack).code == C.UNAUTHENTICATED
        crossed = signed(msgs.Query(kind="status", id="s2"), observer, base + 203)
        ok, refusal = g.query(keys.exec_log(NS), crossed)  # a status query sent to exec/log
        assert not ok and msgs.decode(refusal, msgs.Ack).code == C.FORMAT_ERROR

        child = nodes.children.pop("exec")
        os.killpg(child.pid, signal.SIGKILL)  # no goodbye: only what is on disk counts
        child.wait(10)
        g.session.close()
        g = start(launch, nodes, "exec2", port, *flags)
        assert g.tc(first).code == C.REPLAYED  # the window survived the kill
        assert g.tc(signed(msgs.Pause(id="p105"), operator, base + 105)).code == C.INFEASIBLE
        assert g.tc(signed(msgs.Pause(id="p107b"), operator, base + 107)).code == C.REPLAYED
        assert g.tc(signed(msgs.Pause(id="n1"), operator, base + 300)).code == C.INFEASIBLE
        g.session.close()
    verdicts = [json.loads(r) for r in _records(tmp_path / "r.mcap", "exec/auth")]
    codes = [v["code"] for v in verdicts]
    assert codes.count("FORBIDDEN") == 1 and "UNAUTHENTICATED" in codes and "REPLAYED" in codes


def _records(path: Path, topic: str) -> list[bytes]:
    from oos.executive.recording.mcap_log import read_all

    records, _ = read_all(path)
    return [r.data for r in records if r.topic == topic]


def test_insecure_accepts_unsigned_and_every_status_says_so(tmp_path: Path, launch: Any) -> None:
    port = free_port()
    statuses: list[msgs.Status] = []
    with running_nodes(tmp_path / "logs") as nodes:
        g = start(launch, nodes, "exec", port, "--insecure")
        sub = g.session.declare_subscriber(
            keys.tm_status(NS), lambda s: statuses.append(msgs.decode(s.payload.to_bytes(),
                                                                      msgs.Status)))  # fmt: skip
        token = g.session.liveliness().declare_token(keys.alive("ground", NS))
        ack = g.tc(msgs.encode(msgs.Pause(schema="oos.tc/1", id="u1")))
        assert ack.code == C.INFEASIBLE  # accepted unsigned: the core answered it
        ok, status = g.query(keys.exec_status(NS), b"")
        assert ok and msgs.decode(status, msgs.Status).insecure
        assert wait_for(lambda: len(statuses) >= 1, 10)
        del sub, token
        g.session.close()
        log = nodes.log("exec")
    assert statuses and all(s.insecure for s in statuses)
    assert "INSECURE" in log


def test_without_keys_or_insecure_the_executive_does_not_start(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "oos", "exec", "--scenario", str(SCENARIO)],
        capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.startswith("oos exec: error: no --keys") and "--insecure" in done.stderr


@pytest.fixture(autouse=True)
def _no_user_state(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Nothing of these tests lands in the user's state directory."""
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    yield
