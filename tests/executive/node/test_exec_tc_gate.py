"""The telecommand gate without Zenoh: the decider hands the core only what the gate passed,
records every verdict, and a replay of those records decides the same."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from fake_kinematics import FakeKinematics

from oos import msgs
from oos.executive.node.core import ExecutiveCore
from oos.executive.node.decider import Decider
from oos.executive.node.inputs import Input
from oos.executive.node.tc_auth import (
    ON_LOG,
    ON_STATUS,
    ON_TC,
    VERDICT_TOPIC,
    TcGate,
    default_windows_path,
    judge,
)
from oos.executive.recording.auth_replay import replay_verifier
from oos.executive.scenario.loader import load_scenario
from oos.msgs import keys
from oos.security import as_object, canonical_bytes, load_key_file, sign
from oos.security.provision import Credentials

NS = keys.DEFAULT_NS
C = msgs.ReplyCode


class Tape:
    """A `Recorder` that keeps what it is given."""

    def __init__(self) -> None:
        self.records: list[tuple[str, bytes]] = []

    def input(self, item: Input) -> None:
        self.records.append((f"exec/in/{item.kind}", item.payload))

    def output(self, topic: str, payload: bytes, now: float) -> None:
        self.records.append((topic, payload))

    def snapshot(self) -> bytes:
        return b""


def _core(scenarios: Path) -> ExecutiveCore:
    sc = load_scenario(scenarios / "stack-10-move-1.yaml")
    return ExecutiveCore(sc.state, FakeKinematics(), sc.name)


def _signed(cmd: msgs.Message | dict[str, Any], key: Path, seq: int, ns: str = NS) -> bytes:
    obj = as_object(cmd) if isinstance(cmd, msgs.Message) else cmd
    return canonical_bytes(sign(obj, load_key_file(key), ns, seq))


@pytest.fixture
def gate(credentials: Credentials, tmp_path: Path) -> TcGate:
    return TcGate.from_keys([credentials.ground_keys], tmp_path / "w.sqlite", NS)


def test_only_what_the_gate_passes_reaches_the_core(
    gate: TcGate, credentials: Credentials, scenarios: Path
) -> None:
    tape = Tape()
    decider = Decider(_core(scenarios), None, None, tape, NS, gate)
    decider.start(1.0)
    op = credentials.operator_key
    _, ack = decider.handle(Input("tc", 2.0, msgs.encode(msgs.Pause(schema="oos.tc/1", id="a"))))
    assert ack is not None and ack.code == C.UNAUTHENTICATED and ack.id == "a"
    _, ack = decider.handle(Input("tc", 3.0, _signed(msgs.Abort(id="b"), op, 7)))
    assert ack is not None and ack.code == C.INFEASIBLE  # the core's answer: nothing to abort
    _, ack = decider.handle(Input("tc", 4.0, _signed(msgs.Abort(id="c"), op, 7)))
    assert ack is not None and ack.code == C.REPLAYED
    obs = credentials.observer_key
    answered = decider.query(Input(ON_STATUS, 5.0, _signed(msgs.Query(kind="status"), obs, 1)))
    assert answered is None
    forbidden = decider.query(Input(ON_LOG, 6.0, _signed(msgs.Query(kind="status"), obs, 2)))
    assert forbidden is not None and forbidden.code == C.FORMAT_ERROR
    verdicts = [json.loads(p) for t, p in tape.records if t == VERDICT_TOPIC]
    assert [v["code"] for v in verdicts] == [
        "UNAUTHENTICATED",
        "OK",
        "REPLAYED",
        "OK",
        "FORMAT_ERROR",
    ]
    assert [v["on"] for v in verdicts] == [ON_TC, ON_TC, ON_TC, ON_STATUS, ON_LOG]
    start = json.loads(next(p for t, p in tape.records if t == "exec/in/start"))
    assert start["auth"]["windows"]["1"]["highest"] == "0"  # the window before anything came
    # Each verdict record follows its input; a refused telecommand has no output after it.
    topics = [t for t, _ in tape.records]
    for i, t in enumerate(topics):
        if t == VERDICT_TOPIC:
            assert topics[i - 1].startswith("exec/in/")


def test_a_replay_of_the_records_judges_the_same(
    gate: TcGate, credentials: Credentials, scenarios: Path
) -> None:
    """From the start snapshot, with the keys or without, the same verdict for each input."""
    tape = Tape()
    decider = Decider(_core(scenarios), None, None, tape, NS, gate)
    decider.start(1.0)
    op, obs = credentials.operator_key, credentials.observer_key
    payloads = [_signed(msgs.Pause(id=f"p{s}"), op, s) for s in (100, 90, 100, 20, 95)]
    payloads += [_signed(msgs.Pause(id="ns"), op, 120, "oos/other"), b"{}", b"not json"]
    payloads += [_signed(msgs.Abort(id="x"), obs, 5)]
    for i, p in enumerate(payloads):
        decider.handle(Input("tc", 2.0 + i, p))
    snapshot = json.loads(next(p for t, p in tape.records if t == "exec/in/start"))["auth"]
    recorded = [json.loads(p) for t, p in tape.records if t == VERDICT_TOPIC]
    assert [v["code"] for v in recorded] == [
        "OK", "OK", "REPLAYED", "REPLAYED", "OK", "UNAUTHENTICATED", "UNAUTHENTICATED",
        "FORMAT_ERROR", "FORBIDDEN",
    ]  # fmt: skip
    for sources in ([credentials.ground_keys], []):
        verifier = replay_verifier(snapshot, sources)
        assert verifier is not None
        again = []
        for i, (p, rec) in enumerate(zip(payloads, recorded, strict=True)):
            verifier.now, verifier.recorded = 2.0 + i, rec
            v = judge(ON_TC, p, NS, verifier, insecure=False)
            again.append((str(v.code), v.spi, v.seq))
        assert again == [(r["code"], r["spi"], r["seq"]) for r in recorded]
        assert (verifier.macs_checked > 0) == bool(sources)


def test_insecure_without_keys_takes_everything_and_the_core_says_so(scenarios: Path) -> None:
    core = _core(scenarios)
    core.insecure = True
    decider = Decider(core, None, None, None, NS, TcGate(NS, None, insecure=True))
    out = decider.start(1.0)
    statuses = [o.message for o in out if isinstance(getattr(o, "message", None), msgs.Status)]
    assert statuses and all(s.insecure for s in statuses)
    _, ack = decider.handle(Input("tc", 2.0, msgs.encode(msgs.Pause(schema="oos.tc/1", id="a"))))
    assert ack is not None and ack.code == C.INFEASIBLE


def test_windows_live_next_to_the_state_file_or_in_the_user_state_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    assert (
        default_windows_path(tmp_path / "exec.sqlite", "s1") == tmp_path / "exec.tc-windows.sqlite"
    )
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "st"))
    assert default_windows_path(None, "s1") == tmp_path / "st" / "oos" / "s1" / "tc-windows.sqlite"


def test_a_gate_without_key_files_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no key files"):
        TcGate.from_keys([tmp_path], tmp_path / "w.sqlite", NS)


def test_a_window_that_cannot_be_written_refuses_and_never_accepts(
    gate: TcGate, credentials: Credentials
) -> None:
    assert gate.sadb is not None
    gate.sadb.close()  # every window transaction now fails
    v = gate.check(ON_TC, _signed(msgs.Abort(id="a"), credentials.operator_key, 3), 1.0)
    assert v.code == C.EXECUTION_ERROR and "windows" in v.message
