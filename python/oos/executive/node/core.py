"""The executive's decisions, free of Zenoh and of the clock (docs/executive.md).

`ExecutiveCore` takes inputs (telecommands, arm acks and feedback, state replies, liveliness
changes, ticks, a start, each with the time it was handled) and returns outputs (commands,
stops and state queries for the arm, telemetry). The same inputs in the same order give the
same decisions, which is what lets `oos replay --verify` re-run a recorded session offline.
The Zenoh node (`executive_node`) only moves bytes, and persists the core's state before it
carries out any output (`decider`).

Each input becomes one `machine.On` event; `machine.ARM` and `machine.TELECOMMANDS` name the
action for it from the current wait or mode; `proceed` then decides what to send next. Times
are the executive's own clock: durations measured from `now`, never compared with another
node's clock.
"""

from __future__ import annotations

from oos import msgs
from oos.executive.domain.kinematics import Kinematics
from oos.executive.htn.engine import Limits
from oos.executive.node.arm_actions import ArmActions
from oos.executive.node.core_state import (
    ARM,
    ARM_NODE,
    EK,
    GROUND_NODE,
    Dispatch,
    Output,
    Publish,
    QueryArmState,
    StopArm,
    cut,
)
from oos.executive.node.goal_actions import GoalActions, TcMemory, digest
from oos.executive.node.machine import ARM as ARM_TABLE
from oos.executive.node.machine import TELECOMMANDS, Mode, Note, On, Timing, Wait
from oos.executive.world.state import WorldState

__all__ = [
    "ARM",
    "ARM_NODE",
    "Dispatch",
    "ExecutiveCore",
    "Output",
    "Publish",
    "QueryArmState",
    "StopArm",
]

_TC_EVENTS = {msgs.Goal: On.GOAL, msgs.Pause: On.PAUSE, msgs.Resume: On.RESUME,
              msgs.Abort: On.ABORT}  # fmt: skip


class ExecutiveCore(GoalActions, ArmActions):
    """The executive's state machine. Not thread-safe: one caller feeds it inputs in order."""

    def __init__(
        self,
        model: WorldState,
        kin: Kinematics,
        scenario: str = "",
        step_timeout: float = 30.0,
        plan_limits: Limits | None = None,
        timing: Timing | None = None,
        insecure: bool = False,
        motion: bool = True,
    ) -> None:
        timing = timing or Timing()
        if timing.step_timeout != step_timeout:
            timing = Timing(**{**timing.__dict__, "step_timeout": step_timeout})
        super().__init__(model, kin, scenario, timing, plan_limits)
        self.insecure = insecure
        self.tc_memory = TcMemory()
        if not motion:  # the task plan alone: steps without arm paths
            self.motion = None

    # -- the table -----------------------------------------------------------------------
    def _run(self, on: On, now: float, arg: object = None) -> list[Output]:
        """Runs the arm table's action for `on` in the current wait, then `proceed`."""
        out: list[Output] = []
        action = ARM_TABLE.get((self.arm.wait, on))
        if action is not None:
            getattr(self, f"_on_{action}")(out, now, arg)
            self._proceed(out, now)
        return out

    # -- inputs --------------------------------------------------------------------------
    def on_telecommand(self, tc: msgs.Telecommand, now: float) -> tuple[msgs.Ack, list[Output]]:
        """A telecommand from the ground: the coded reply and what to do."""
        out: list[Output] = []
        kind = type(tc).__name__.lower()
        ack: msgs.Ack
        first = self.tc_memory.recall(tc.id)
        if first is not None:
            ack = self._answer_repeat(tc, first)
            self._event(out, now, Note.TC_REPLAYED, f"{kind} {tc.id}: {ack.code} {ack.message}")
            return ack, out
        action = TELECOMMANDS.get((self.progress.mode, _TC_EVENTS[type(tc)]), "refuse")
        ack = getattr(self, f"_on_{action}")(out, now, tc)
        done = EK.TC_ACCEPTED if ack.ok else EK.TC_REJECTED
        self._event(out, now, done, f"{kind} {tc.id}: {ack.code} {ack.message}")
        self.tc_memory.remember(tc.id, (digest(tc), str(ack.code), cut(ack.message)))
        self._proceed(out, now)
        return ack, out

    def on_ack(self, command_id: str, ack: msgs.Ack, now: float) -> list[Output]:
        """The arm's reply to a command or a stop we sent."""
        a = self.arm
        if a.stop_id is not None and command_id == a.stop_id:
            return self._run(On.STOP_ANSWER, now, ack)
        pending = a.pending
        if pending is None or command_id != pending.id:
            if command_id in a.recent and ack.code in (msgs.ReplyCode.OK, msgs.ReplyCode.REPLAYED):
                ended = ack.feedback is not None and ack.feedback.terminal
                return self._run(On.STRAY, now, (command_id, ended))
            return []
        if ack.code == msgs.ReplyCode.OK:
            return self._run(On.ACCEPTED, now)
        if ack.code == msgs.ReplyCode.REPLAYED and ack.feedback is not None:
            if ack.feedback.terminal:
                return self.on_feedback(ack.feedback, now)
            return self._run(On.ACCEPTED, now)
        return self._run(On.REFUSED, now, ack)  # a REPLAYED without feedback: its signature

    def on_feedback(self, fb: msgs.ArmFeedback, now: float) -> list[Output]:
        """Feedback from the arm: the command in flight's, or late word of an older one."""
        pending = self.arm.pending
        if pending is None or fb.id != pending.id:
            if fb.id in self.arm.recent:
                return self._run(On.STRAY, now, (fb.id, fb.terminal))
            return []  # not ours, or already settled (a repeat, or reordered behind the end)
        if not fb.terminal:
            return [] if pending.acked else self._run(On.ACCEPTED, now)
        ok = fb.status is msgs.FeedbackStatus.SUCCEEDED
        return self._run(On.SUCCEEDED if ok else On.FAILED, now, fb)

    def on_arm_state(self, reply: msgs.StateReply, now: float) -> list[Output]:
        """The arm's ground truth, if it answers the current query."""
        a = self.arm
        if a.wait is not Wait.READ or (reply.id is not None and reply.id != a.read_id):
            return []  # unasked, or the answer to a query given up on
        return self._run(On.STATE, now, reply)

    def on_state_error(self, ack: msgs.Ack, now: float) -> list[Output]:
        """The arm could not answer the current state query (its error reply)."""
        if self.arm.wait is not Wait.READ:
            return []
        return self._run(On.STATE_ERROR, now, cut(f"{ack.code} {ack.message}"))

    def on_link(self, node: str, up: bool, now: float) -> list[Output]:
        """A liveliness change of the arm (`arm-worker`) or the ground (`ground`). A loss of
        the arm counts once it has lasted `timing.link_debounce` (see `on_tick`)."""
        out: list[Output] = []
        if node == GROUND_NODE:
            if up != self.ground_present:
                self.ground_present = up
                kind = EK.LINK_RESTORED if up else EK.LINK_LOST
                text = "ground link " + ("restored" if up else "lost: telemetry buffered")
                self._event(out, now, kind, text)
                self._status(out, now)
            return out
        if node != ARM_NODE or up == self.arm_present:
            return out
        self.arm_present = up
        if not up:
            self.arm_down_since = now
            self._status(out, now)
            return out
        was_lost, self.arm_lost, self.arm_down_since = self.arm_lost, False, None
        if was_lost:
            self._event(out, now, EK.LINK_RESTORED, "arm is back; reading its state")
        self._status(out, now)
        return out + self._run(On.ARM_BACK, now)

    def on_tick(self, now: float) -> list[Output]:
        """The clock: a lasting liveliness loss, the current wait's deadline, a heartbeat."""
        out: list[Output] = []
        loss = self._loss_due()
        if loss is not None and now >= loss:
            self.arm_lost = True
            gone = f"{now - loss + self.timing.link_debounce:.1f} s"
            self._event(out, now, EK.LINK_LOST, f"arm liveliness token gone for {gone}")
            out += self._run(On.ARM_LOST, now)
        timer = self._timer()
        if timer is not None and now >= timer:
            out += self._run(On.TIMER, now)
        if self.ground_present and now - self.last_status_at >= self.timing.heartbeat:
            self._status(out, now)
        return out

    def on_start(self, now: float, notes: tuple[str, ...] = ()) -> list[Output]:
        """The executive (re)started; `notes` say what was found on disk (a state file set
        aside). The arm is read before anything is sent, whatever the saved wait was."""
        out: list[Output] = []
        for note in notes:
            self._event(out, now, Note.STORE_SET_ASIDE, note)
        out += self._run(On.START, now)
        self._status(out, now)
        return out

    # -- the executive's own troubles ----------------------------------------------------
    def on_fault(self, reason: str, now: float) -> list[Output]:
        """The executive cannot trust itself (its state file cannot be written, a decision
        raised): hold safe with the reason. Nothing else changes."""
        out: list[Output] = []
        p = self.progress
        if p.mode is Mode.HOLDING and p.detail == cut(reason):
            return out
        if p.mode in (Mode.ACTIVE, Mode.PAUSED) or p.mode is Mode.HOLDING:
            self._hold(out, now, reason)
        else:
            self._event(out, now, Note.SAFE_HOLD, reason)
            self._status(out, now)
        return out

    @property
    def mode(self) -> Mode:
        return self.progress.mode
