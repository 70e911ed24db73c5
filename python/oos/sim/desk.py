"""The command desk: decides the reply to every arm command, and runs accepted ones.

Kept apart from Zenoh so that the rules of the contract (msgs README: idempotency,
deadlines, BUSY) read in one place and can be driven without a session. The order of the
checks is the contract's: an unreadable payload gets FORMAT_ERROR/VALIDATION_ERROR, a known
id REPLAYED (even while it runs, so a resend after a lost reply learns where it is), then
BUSY, TIMEOUT, INFEASIBLE; only then is the command accepted and counted for the fault
script. Only accepted ids are remembered: a refused command never ran, so its id may be
sent again.

Execution runs in one worker thread per command (the arm does one at a time), never in a
Zenoh handler; the terminal feedback is recorded and `busy` cleared *before* it is
published, so an executive reacting at once to `succeeded` is not told BUSY.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from oos import msgs
from oos.executive.domain.steps import op_name
from oos.msgs import ArmFeedback, FeedbackStatus, ReplyCode
from oos.msgs.plan import describe_step
from oos.sim.faults import FaultPlan
from oos.sim.truth import GroundTruth, Outcome

log = logging.getLogger("oos.sim.arm")

DURATIONS = {"position_servicer": 2.0, "pick": 1.5, "place": 1.5, "lock": 0.5, "unlock": 0.5}
"""Simulated seconds per operator at speed 1 (divided by `--speed`; speed 0 = instant)."""
TICK = 0.25
"""Seconds between `running` feedbacks while a step runs."""


class After(Enum):
    """What the node must do once the reply to a command has gone out."""

    NOTHING = "nothing"
    RUN = "run"
    DROP_LINK = "drop_link"
    CRASH = "crash"


@dataclass(frozen=True)
class Decision:
    """The reply to send, and what follows it (`command` is set when accepted)."""

    ack: msgs.Ack
    after: After = After.NOTHING
    command: msgs.ArmCommand | None = None
    number: int = 0


class CommandDesk:
    """Replies to commands and executes the accepted ones against the ground truth."""

    def __init__(
        self,
        truth: GroundTruth,
        faults: FaultPlan,
        speed: float,
        publish: Callable[[ArmFeedback], None],
        on_executed: Callable[[], None] = lambda: None,
    ) -> None:
        self.truth = truth
        self.faults = faults
        self.speed = speed
        self.publish = publish
        self.on_executed = on_executed
        self.accepted = 0
        self.busy: str | None = None
        self.latest: dict[str, ArmFeedback] = {}
        self._lock = threading.Lock()
        self._worker: threading.Thread | None = None

    def decide(self, data: bytes) -> Decision:
        """The reply to one command payload; reserves the arm when it accepts."""
        try:
            cmd = msgs.decode(data, msgs.ArmCommand)
        except msgs.DecodeError as e:
            return Decision(msgs.Ack(id=e.id, code=e.code, message=str(e)))
        with self._lock:
            if cmd.id in self.latest:
                fb = self.latest[cmd.id]
                return Decision(_ack(cmd, ReplyCode.REPLAYED, f"already {fb.status}", fb))
            if self.busy is not None:
                return Decision(_ack(cmd, ReplyCode.BUSY, f"executing {self.busy}"))
            if time.time() > cmd.deadline:
                return Decision(_ack(cmd, ReplyCode.TIMEOUT, "arrived after its deadline"))
            reason = self.truth.check(cmd.step)
            if reason is not None:
                return Decision(_ack(cmd, ReplyCode.INFEASIBLE, reason))
            self.accepted += 1
            n = self.accepted
            self.busy = cmd.id
            self.latest[cmd.id] = self._feedback(cmd.id, FeedbackStatus.RUNNING)
        after = After.RUN
        if n == self.faults.crash_at:
            after = After.CRASH
        elif n in self.faults.link_drops:
            after = After.DROP_LINK
        log.info("accepted #%d %s: %s", n, cmd.id, describe_step(cmd.step))
        return Decision(_ack(cmd, ReplyCode.OK, "accepted"), after, cmd, n)

    def start(self, decision: Decision) -> None:
        """Runs an accepted command in the worker thread (call after the reply is sent)."""
        assert decision.command is not None
        self._worker = threading.Thread(
            target=self._run,
            args=(decision.command, decision.number),
            name=f"exec-{decision.number}",
            daemon=True,
        )
        self._worker.start()

    def wait_idle(self, timeout: float) -> None:
        """Let a running command finish (at exit), up to `timeout` s."""
        if self._worker is not None:
            self._worker.join(timeout)

    def _run(self, cmd: msgs.ArmCommand, n: int) -> None:
        try:
            self._execute(cmd, n)
        except Exception as e:  # a stub bug must not leave the arm busy forever
            log.exception("command %s crashed the stub", cmd.id)
            outcome = Outcome(ReplyCode.EXECUTION_ERROR, f"arm stub error: {e!r}")
            self._emit(cmd.id, FeedbackStatus.FAILED, outcome, terminal=True)

    def _execute(self, cmd: msgs.ArmCommand, n: int) -> None:
        duration = DURATIONS[op_name(cmd.step)] / self.speed if self.speed > 0 else 0.0
        start = self.truth.arm_state().joints
        target = tuple(getattr(cmd.step, "joints", ())) or start
        self._emit(cmd.id, FeedbackStatus.RUNNING, joints=start)
        t0 = time.time()
        late = t0 + duration > cmd.deadline
        run_for = max(0.0, min(duration, cmd.deadline - t0)) if late else duration
        ticks = max(1, round(run_for / TICK))
        for i in range(1, ticks):
            time.sleep(run_for / ticks)
            frac = i / ticks * (run_for / duration if duration else 1.0)
            self._emit(
                cmd.id, FeedbackStatus.RUNNING, progress=frac, joints=_mix(start, target, frac)
            )
        time.sleep(run_for / ticks)
        if late:
            outcome = Outcome(
                ReplyCode.TIMEOUT, f"cannot finish {duration:.2f} s of work by the deadline"
            )
        elif n in self.faults.fail:
            outcome = Outcome(self.faults.fail[n], f"injected failure of command #{n}")
        else:
            outcome = self.truth.execute(cmd.id, cmd.step)
        progress = 1.0 if outcome.ok else (run_for / duration if duration else 0.0)
        status = FeedbackStatus.SUCCEEDED if outcome.ok else FeedbackStatus.FAILED
        log.info("%s #%d %s: %s %s", status, n, cmd.id, outcome.code, outcome.message)
        self._emit(cmd.id, status, outcome, progress, terminal=True)
        if outcome.ok:
            self.on_executed()

    def _emit(
        self,
        cid: str,
        status: FeedbackStatus,
        outcome: Outcome | None = None,
        progress: float = 0.0,
        joints: tuple[float, ...] | None = None,
        terminal: bool = False,
    ) -> None:
        fb = self._feedback(cid, status, outcome, progress, joints)
        with self._lock:
            self.latest[cid] = fb
            if terminal:
                self.busy = None
        self.publish(fb)

    def _feedback(
        self,
        cid: str,
        status: FeedbackStatus,
        outcome: Outcome | None = None,
        progress: float = 0.0,
        joints: tuple[float, ...] | None = None,
    ) -> ArmFeedback:
        arm = self.truth.arm_state()
        if joints is not None:
            arm = msgs.ArmState(joints=joints, grasped=arm.grasped)
        return ArmFeedback(
            id=cid,
            time=time.time(),
            status=status,
            code=outcome.code if outcome else ReplyCode.OK,
            message=outcome.message if outcome else "",
            progress=min(1.0, max(0.0, progress)),
            arm=arm,
            fault=outcome.fault if outcome else None,
        )


def _ack(
    cmd: msgs.ArmCommand, code: ReplyCode, message: str, fb: ArmFeedback | None = None
) -> msgs.Ack:
    return msgs.Ack(id=cmd.id, code=code, message=message, feedback=fb)


def _mix(a: tuple[float, ...], b: tuple[float, ...], frac: float) -> tuple[float, ...]:
    """Joints a fraction of the way from `a` to `b` (b alone when the lengths differ)."""
    if len(a) != len(b):
        return b if frac >= 0.5 else a
    return tuple(x + (y - x) * frac for x, y in zip(a, b, strict=True))
