"""What the executive does when the arm refuses the signature of its command: it holds
safe at once and says why, since sending again with the same keys cannot help; a REPLAYED
that carries the first run's feedback (a repeated command id) is still an answer."""

from __future__ import annotations

import pytest
from core_driver import OK, RUNNING, C, Driver, started

from oos import msgs

ARM = msgs.ArmState(joints=(0.0,) * 7)


@pytest.mark.parametrize(
    ("code", "message"),
    [
        (C.UNAUTHENTICATED, "bad MAC for SPI 101"),
        (C.FORBIDDEN, "role operator (SPI 1) does not grant arm-command"),
        (C.REPLAYED, "sequence number 7 was already accepted (SPI 101)"),
    ],
)
def test_a_refused_signature_holds_safe_at_once_with_the_reason(
    code: msgs.ReplyCode, message: str
) -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id, code, message)
    assert d.state() == "holding_safe"
    detail = d.statuses()[-1].detail
    assert "signature" in detail and str(code) in detail and message in detail
    sent = len(d.commands())
    for _ in range(5):
        d.tick(dt=10.0)
    assert len(d.commands()) == sent  # nothing is sent again


def test_a_replayed_command_id_with_its_feedback_is_still_an_answer() -> None:
    d = Driver()
    p1 = started(d)
    running = msgs.ArmFeedback(id=p1.id, time=1.0, status=RUNNING, arm=ARM)
    d.ack(p1.id, C.REPLAYED, "already running", feedback=running)
    assert d.state() == "executing"


def test_other_refusals_are_retried_as_before() -> None:
    d = Driver()
    p1 = started(d)
    d.ack(p1.id, C.INFEASIBLE, "lock does not exist")
    assert d.state() != "holding_safe"
    assert d.tc(msgs.Abort(id="a1")).code == OK
