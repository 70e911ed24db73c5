"""Faults of the arm stub a campaign mixes: late BUSY, clock skew, reordered feedback, a
restart from the saved state; and the stop's race with the end of a step (in-process)."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import pytest

from oos import msgs
from oos.data import SCENARIOS
from oos.msgs import FeedbackStatus, ReplyCode
from oos.sim.desk import STOPPED, CommandDesk
from oos.sim.faults import FaultError, FaultPlan, parse_faults
from oos.sim.outbox import FeedbackOutbox
from oos.sim.truth import GroundTruth


def _desk(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, faults: FaultPlan, speed: float = 0
) -> tuple[CommandDesk, list[msgs.ArmFeedback]]:
    monkeypatch.setenv("OOS_CACHE_DIR", sim_env["OOS_CACHE_DIR"])
    truth = GroundTruth.from_scenario(SCENARIOS / "stack-10-move-1.yaml", faults)
    sent: list[msgs.ArmFeedback] = []
    return CommandDesk(truth, faults, speed, sent.append), sent


def _cmd(cid: str, step: msgs.Step, deadline: float | None = None) -> bytes:
    return msgs.encode(msgs.ArmCommand(id=cid, deadline=deadline or time.time() + 30, step=step))


def test_late_busy_is_once_and_not_counted(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, plan_steps: Any
) -> None:
    desk, _ = _desk(
        sim_env, monkeypatch, FaultPlan(late_busy={2: 0.5}, fail={2: ReplyCode.TIMEOUT})
    )
    first = desk.decide(_cmd("a", plan_steps[0]))
    desk.start(first)
    desk.wait_idle(5)
    held = desk.decide(_cmd("b", plan_steps[1]))
    assert held.ack.code == ReplyCode.BUSY and held.delay == 0.5 and held.command is None
    assert desk.busy is None and desk.late_busy == ["b"] and desk.accepted == 1
    again = desk.decide(_cmd("b", plan_steps[1]))  # refused ids are not remembered
    assert again.ack.code == ReplyCode.OK and again.number == 2 and again.delay == 0


def test_clock_skew_moves_the_deadline_check(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, plan_steps: Any
) -> None:
    ahead, _ = _desk(sim_env, monkeypatch, FaultPlan(clock_skew=60.0))
    d = ahead.decide(_cmd("a", plan_steps[0], deadline=time.time() + 30))
    assert d.ack.code == ReplyCode.TIMEOUT  # on the arm's clock it arrived 30 s late
    behind, sent = _desk(sim_env, monkeypatch, FaultPlan(clock_skew=-60.0))
    d = behind.decide(_cmd("b", plan_steps[0], deadline=time.time() - 30))
    assert d.ack.code == ReplyCode.OK
    behind.start(d)
    behind.wait_idle(5)
    assert sent[-1].status == FeedbackStatus.SUCCEEDED
    assert abs(sent[-1].time - (time.time() - 60)) < 5  # stamped on the arm's clock


def test_reordered_feedback_swaps_pairs() -> None:
    class Pub:
        def __init__(self) -> None:
            self.got: list[bytes] = []

        def put(self, data: bytes) -> None:
            self.got.append(data)

    box = FeedbackOutbox(reorder=True)
    pub = Pub()
    box.attach(pub)  # type: ignore[arg-type]
    arm = msgs.ArmState(joints=(), grasped=None)
    fbs = [
        msgs.ArmFeedback(id="a", time=1.0, status=FeedbackStatus.RUNNING, arm=arm),
        msgs.ArmFeedback(id="a", time=2.0, status=FeedbackStatus.SUCCEEDED, arm=arm),
        msgs.ArmFeedback(id="b", time=3.0, status=FeedbackStatus.RUNNING, arm=arm),
    ]
    for fb in fbs:
        box.send(fb)
    deadline = time.monotonic() + 5
    while len(pub.got) < 3 and time.monotonic() < deadline:
        time.sleep(0.02)
    box.close()
    times = [msgs.decode(d, msgs.ArmFeedback).time for d in pub.got]
    assert times == [2.0, 1.0, 3.0]  # the pair swapped, the lone one out after the hold


def test_stop_racing_the_end_of_a_step_is_one_or_the_other(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, plan_steps: Any
) -> None:
    """Whatever the interleaving, the stop's reply and the command's end agree: either the
    stop halted it (FAILED stopped, world unchanged) or it says it came too late / after."""
    for i in range(30):
        desk, sent = _desk(sim_env, monkeypatch, FaultPlan())
        d = desk.decide(_cmd(f"c{i}", plan_steps[0]))
        acks: list[msgs.Ack] = []
        t = threading.Thread(target=lambda: acks.append(desk.stop(_stop(f"s{i}"))))  # noqa: B023
        t.start()
        desk.start(d)
        desk.wait_idle(5)
        t.join(5)
        end = [f for f in sent if f.terminal]
        assert len(end) == 1
        if acks[0].message.startswith("stopping"):
            assert end[0].message == STOPPED and desk.truth.executed == []
        else:
            assert end[0].status == FeedbackStatus.SUCCEEDED and desk.truth.executed == [f"c{i}"]


def _stop(sid: str) -> bytes:
    return msgs.encode(msgs.ArmStop(id=sid))


def test_restart_from_the_state_file_keeps_world_and_ids(
    start_sim: Any, feedback_log: Any, plan_steps: Any, tmp_path: Any, helpers: Any
) -> None:
    saved = tmp_path / "arm-state.json"
    sim = start_sim("--state-file", str(saved), "--crash-at", "3")
    log = feedback_log(sim)
    time.sleep(0.2)
    for i in range(2):
        assert sim.command(f"c{i}", plan_steps[i]).code == ReplyCode.OK
        assert log.terminal(f"c{i}").status == FeedbackStatus.SUCCEEDED
    world = sim.state().world
    assert sim.command("c2", plan_steps[2]).code == ReplyCode.OK  # then the crash
    assert sim.proc.wait(timeout=10) == 17
    again = start_sim("--state-file", str(saved))
    state = again.state()
    assert helpers.as_builtins(state.world) == helpers.as_builtins(world)
    assert state.arm.grasped is not None
    replay = again.command("c1", plan_steps[1])
    assert replay.code == ReplyCode.REPLAYED and replay.feedback is not None
    assert replay.feedback.status == FeedbackStatus.SUCCEEDED
    assert again.command("c2", plan_steps[2]).code == ReplyCode.OK  # it never ran: runs now
    again.wait_idle()
    again.proc.terminate()
    again.proc.wait(timeout=10)
    report = json.loads(again.report.read_text())
    assert report["executed"] == ["c0", "c1", "c2"]
    assert [c["n"] for c in report["commands"]] == [1, 2, 3, 4]
    assert report["commands"][2]["status"].startswith("lost")


def test_a_foreign_state_file_is_refused(start_sim: Any, tmp_path: Any, helpers: Any) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "something/else"}')
    import subprocess
    import sys

    code = (
        "import sys; from oos.cli.main import main; sys.exit(main(['sim', '--scenario', "
        f"{str(helpers.scenario)!r}, '--insecure', '--state-file', {str(bad)!r}]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "bad.json" in out.stderr and "schema" in out.stderr


@pytest.mark.parametrize(
    ("doc", "text"),
    [
        ({"late_busy": [{"command": 1}]}, "seconds"),
        ({"clock_skew": "soon"}, "may be negative"),
        ({"reorder_feedback": 1}, "true or false"),
    ],
)
def test_bad_new_fault_entries_name_the_entry(doc: Any, text: str) -> None:
    with pytest.raises(FaultError, match=text):
        parse_faults(doc, "f.yaml")
