"""The executive under faults: what it remembers (state file, telemetry buffer, onboard
recording). One test (or a few) per fault, each failing on the executive before its state
machine was written down.

Faults: 3 telecommands were not idempotent; 7 telemetry seq went backwards after a restart;
8 the blackout buffer was unbounded, not persisted, flushed in the decision thread, and a
restart overwrote the recording; 9 a failing state file left a telecommand unanswered;
10 the state file was not durable, versioned or checked.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from core_driver import (
    OK,
    C,
    Driver,
    answer_queries,
    goal_of,
    one_step_per_id,
    started,
)

from oos import msgs
from oos.executive.node.core import Publish


# -- 3. telecommands are idempotent; arm ids never collide -------------------------------------
def test_fault03_a_resent_telecommand_gets_replayed_with_its_first_answer(tmp_path: Path) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    d.arm(True)
    goal = goal_of()
    first = d.tc(goal)
    assert first.code == OK
    again = d.tc(goal)
    assert again.code == C.REPLAYED and first.message in again.message
    abort = msgs.Abort(id="a1")
    assert d.tc(abort).code == OK
    assert d.tc(abort).code == C.REPLAYED
    d.restart()
    assert d.tc(goal).code == C.REPLAYED  # remembered across a restart: no goal "g1" again
    assert d.tc(msgs.Pause(id="g1")).code == C.VALIDATION_ERROR  # one id, another command
    d.tc(goal_of(goal_id="g2"))
    assert one_step_per_id(d.commands())
    d.close()


# -- 7. telemetry seq strictly increases across restarts --------------------------------------
def test_fault07_telemetry_seq_increases_across_a_restart(tmp_path: Path) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    d.alive("ground", True)
    p1 = started(d)
    d.ack(p1.id)
    d.succeed(p1, dt=1.0)
    for _ in range(20):
        d.tick(dt=1.0)  # heartbeats
    highest = max(d.seqs())
    before = len(d.outputs)
    d.restart()
    d.alive("ground", True)
    d.tick(dt=1.0)
    after = [o.message.seq for o in d.outputs[before:] if isinstance(o, Publish)]
    assert after and min(after) > highest
    d.close()


# -- 8. the blackout buffer: bounded, persisted, off the decision thread ------------------------
def test_fault08_an_idle_blackout_piles_up_no_heartbeats() -> None:
    d = Driver()
    d.alive("ground", True)
    d.alive("ground", False, dt=1.0)
    before = len(d.outputs)
    for _ in range(3600):  # an idle hour without the ground
        d.tick(dt=1.0)
    assert len(d.outputs) - before < 10


def _buffer(
    send: Callable[[str, bytes], None], lease_s: float = 0.05
) -> object:  # the class under test, whatever its constructor's extras
    from oos.executive.node.telemetry import TelemetryBuffer

    return TelemetryBuffer(send, lease_s)


def _tm(kind: str, seq: int) -> tuple[str, bytes]:
    key = f"oos/servicer1/tm/{kind}"
    if kind == "event":
        return key, msgs.encode(msgs.Event(seq=seq, time=1.0, kind="note"))
    if kind == "plan":
        stats = msgs.PlannerStats(time_ms=0.0, expansions=0)
        return key, msgs.encode(msgs.Plan(scenario="s", seq=seq, planner=stats, steps=()))
    return key, msgs.encode(msgs.Status(seq=seq, time=1.0, state=msgs.ExecState.IDLE))


def _drain(buf: object) -> None:
    assert hasattr(buf, "drain"), "no way to wait for the sender"
    assert buf.drain(10.0)


def test_fault08_the_blackout_buffer_is_bounded_and_keeps_events_plans_and_the_last_status() -> (
    None
):
    sent: list[tuple[str, bytes]] = []
    buf = _buffer(lambda k, p: sent.append((k, p)))
    seq = 0
    kinds = ["status"] * 200 + ["event", "plan"]
    for _ in range(250):  # 50,500 messages while the ground is away
        for kind in kinds:
            seq += 1
            buf.publish(*_tm(kind, seq))  # type: ignore[attr-defined]
    buf.ground_back()  # type: ignore[attr-defined]
    _drain(buf)
    got = [json.loads(p) for _, p in sent]
    assert len(got) < 30_000
    assert sum(1 for k, _ in sent if k.endswith("event")) == 250
    assert sum(1 for k, _ in sent if k.endswith("plan")) == 250
    assert any(m["seq"] == seq - 2 for m in got)  # the last status
    buf.close()  # type: ignore[attr-defined]


def test_fault08_what_went_out_just_before_a_window_closed_is_sent_again() -> None:
    sent: list[tuple[str, bytes]] = []
    buf = _buffer(lambda k, p: sent.append((k, p)), lease_s=1.0)
    for seq in range(1, 11):
        buf.publish(*_tm("event", seq))  # type: ignore[attr-defined]
    time.sleep(2.5)  # published long (two leases) before the window opens
    buf.ground_back()  # type: ignore[attr-defined]
    _drain(buf)
    buf.ground_lost()  # type: ignore[attr-defined]  # the window closed at once
    buf.ground_back()  # type: ignore[attr-defined]
    _drain(buf)
    seqs = [json.loads(p)["seq"] for _, p in sent]
    assert seqs.count(10) == 2 and seqs.count(1) == 2
    buf.close()  # type: ignore[attr-defined]


def test_fault08_a_blocked_downlink_does_not_block_the_caller() -> None:
    release = threading.Event()
    buf = _buffer(lambda k, p: release.wait(30))
    buf.publish(*_tm("event", 1))  # type: ignore[attr-defined]
    returned = threading.Event()

    def back() -> None:
        buf.ground_back()  # type: ignore[attr-defined]
        buf.publish(*_tm("event", 2))  # type: ignore[attr-defined]
        returned.set()

    threading.Thread(target=back, daemon=True).start()
    try:
        assert returned.wait(5.0), "the decision thread waited on the downlink"
    finally:
        release.set()
    buf.close()  # type: ignore[attr-defined]


def test_fault08_buffered_telemetry_survives_a_restart(tmp_path: Path) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    started(d)  # no ground: everything is buffered
    seqs = {o.message.seq for o in d.outputs if isinstance(o, Publish)}
    d.restart()
    assert d.decider is not None
    waiting = {seq for seq, _key, _payload in d.decider.downlink.waiting()}
    assert seqs <= waiting
    d.close()


def test_fault08_a_restart_with_the_same_record_path_keeps_the_first_recording(
    tmp_path: Path,
) -> None:
    from oos.executive.node.inputs import Input
    from oos.executive.recording.mcap_log import read_log
    from oos.executive.recording.onboard import OnboardLog

    path = tmp_path / "onboard.mcap"
    first = OnboardLog(path, "oos/servicer1", {"run": "1"})
    first.input(Input("tick", 1.0, b"{}"))
    first.close()
    second = OnboardLog(path, "oos/servicer1", {"run": "2"})
    second.input(Input("tick", 2.0, b"{}"))
    second.input(Input("tick", 3.0, b"{}"))
    second.close()
    assert [r.log_time for r in read_log(path)] == [1_000_000_000]
    assert second.path != path and len(list(read_log(second.path))) == 2


def test_fault09_a_failing_state_file_still_answers_and_holds_safe(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    d.arm(True)
    store = d.decider.store if d.decider is not None else d.store

    def disk_full(*_: object, **__: object) -> None:
        raise OSError(28, "No space left on device")

    for name in ("save", "commit"):
        if hasattr(store, name):
            monkeypatch.setattr(store, name, disk_full)
    ack = d.tc(goal_of())  # answered, whatever the answer
    assert ack.code != OK
    assert d.state() == "holding_safe" and "space" in d.statuses()[-1].detail
    assert d.tc(msgs.Pause(id="p1")).code == C.INFEASIBLE


# -- 10. persistence: durable, versioned, never someone else's ---------------------------------
def test_fault10_the_state_file_is_durable_and_versioned(tmp_path: Path) -> None:
    from oos.executive.node.store import ExecutiveStore

    path = tmp_path / "exec.sqlite"
    store = ExecutiveStore(path)
    settings = store.settings()
    assert settings["synchronous"] == 2  # FULL
    store.close()
    with sqlite3.connect(path) as con:
        version = con.execute("PRAGMA user_version").fetchone()[0]
        assert version >= 2
        con.execute(f"PRAGMA user_version = {version + 1}")  # as a newer executive left it
    with pytest.raises(ValueError, match=r"exec\.sqlite"):
        ExecutiveStore(path)
    assert path.exists()  # refused, not touched


@pytest.mark.parametrize("damage", ["corrupt", "foreign", "unversioned"])
def test_fault10_a_damaged_or_foreign_state_file_is_set_aside(tmp_path: Path, damage: str) -> None:
    path = tmp_path / "exec.sqlite"
    if damage == "corrupt":
        path.write_bytes(b"SQLite format 3\x00" + b"\x13" * 4000)
    elif damage == "unversioned":  # as executives wrote it before state files had a version
        with sqlite3.connect(path) as con:
            con.execute("CREATE TABLE executive (id INTEGER PRIMARY KEY, progress TEXT, "
                        "world BLOB, faults BLOB, seq INTEGER)")  # fmt: skip
            con.execute("INSERT INTO executive VALUES (1, '{\"dispatches\": 7}', '', '', 40)")
    else:
        other = Driver(scenario="exchange-plate-3x3.yaml", store_path=path)
        other.arm(True)
        other.tc(goal_of("exchange-plate-3x3.yaml"))
        other.close()
    d = Driver(store_path=path)
    d.feed("start", b"{}")
    aside = [p for p in tmp_path.iterdir() if p.name.startswith("exec.sqlite.")]
    assert any(damage in p.name for p in aside), aside
    if damage == "unversioned":  # its counters carried over: seq on, no arm id again
        assert min(d.seqs()) > 40 and d.core.arm_ids >= 7
    kinds = [e.kind for e in d.events()]
    assert "store_set_aside" in kinds
    assert d.state() == "idle"
    assert d.tc(goal_of()).code == OK
    d.close()


def test_fault10_arm_ids_are_never_reused_across_restarts(tmp_path: Path) -> None:
    d = Driver(store_path=tmp_path / "exec.sqlite")
    p1 = started(d)
    for _ in range(3):
        d.restart()
        answer_queries(d, d.tick(dt=1.0))
        d.tick(dt=1.0)
    assert d.tc(msgs.Abort(id="a1")).code == OK
    d.tc(goal_of(goal_id="g2"))
    assert p1.id in [c.id for c in d.commands()]
    assert one_step_per_id(d.commands())
    d.close()
