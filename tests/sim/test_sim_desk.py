"""The command desk and the ground truth in-process (no Zenoh): the contract's rules."""

from __future__ import annotations

import time
from typing import Any

import pytest

from oos import msgs
from oos.data import SCENARIOS
from oos.msgs import FeedbackStatus, ReplyCode
from oos.sim.desk import After, CommandDesk
from oos.sim.faults import FaultError, FaultPlan, parse_faults
from oos.sim.truth import GroundTruth


def _desk(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, faults: FaultPlan, speed: float = 0
) -> tuple[CommandDesk, list[msgs.ArmFeedback]]:
    monkeypatch.setenv("OOS_CACHE_DIR", sim_env["OOS_CACHE_DIR"])
    scenario = SCENARIOS / "stack-10-move-1.yaml"
    sent: list[msgs.ArmFeedback] = []
    return CommandDesk(
        GroundTruth.from_scenario(scenario, faults), faults, speed, sent.append
    ), sent


def _cmd(cid: str, step: msgs.Step) -> bytes:
    return msgs.encode(msgs.ArmCommand(id=cid, deadline=time.time() + 30, step=step))


def test_replayed_while_running_and_feedback_order(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, plan_steps: Any
) -> None:
    desk, sent = _desk(sim_env, monkeypatch, FaultPlan(), speed=8)
    d = desk.decide(_cmd("a", plan_steps[0]))
    assert d.ack.code == ReplyCode.OK and d.after is After.RUN and d.number == 1
    desk.start(d)
    again = desk.decide(_cmd("a", plan_steps[0]))
    assert again.ack.code == ReplyCode.REPLAYED and again.ack.feedback is not None
    assert again.ack.feedback.status == FeedbackStatus.RUNNING
    assert desk.decide(_cmd("b", plan_steps[0])).ack.code == ReplyCode.BUSY
    desk.wait_idle(5)
    assert [f.status for f in sent][-1] == FeedbackStatus.SUCCEEDED
    assert all(f.status == FeedbackStatus.RUNNING for f in sent[:-1]) and len(sent) >= 2
    assert [f.progress for f in sent] == sorted(f.progress for f in sent)
    assert desk.busy is None and desk.truth.executed == ["a"]
    assert tuple(desk.truth.report()["world"]["servicer"]["cell"]) == tuple(plan_steps[0].pose.cell)


def test_crash_and_drop_are_announced(
    sim_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, plan_steps: Any
) -> None:
    desk, _ = _desk(sim_env, monkeypatch, FaultPlan(crash_at=2, link_drops={1: 1.0}))
    d = desk.decide(_cmd("a", plan_steps[0]))
    assert d.after is After.DROP_LINK
    desk.start(d)
    desk.wait_idle(5)
    assert desk.decide(_cmd("b", plan_steps[1])).after is After.CRASH


@pytest.mark.parametrize(
    ("doc", "text"),
    [
        ({"fail": [{"command": 0}]}, "command number >= 1"),
        ({"fail": [{"command": 1, "code": "OK"}]}, "expected one of"),
        ({"jammed_locks": [[["M1", "+q"], ["M2", "-x"]]]}, "unknown face"),
        ({"link_drops": [{"command": 1}]}, "seconds"),
        ({"crash": 3}, "unknown key"),
        ({"duplicate_feedback": "yes"}, "true or false"),
    ],
)
def test_bad_fault_scripts_name_the_entry(doc: Any, text: str) -> None:
    with pytest.raises(FaultError, match=text):
        parse_faults(doc, "f.yaml")
