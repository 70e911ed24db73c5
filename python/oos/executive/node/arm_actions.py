"""The actions of the arm table (`machine.ARM`): what the executive does with the arm's
replies, feedback and state, with deadlines, and with the arm's liveliness.

Rules every action keeps (docs/executive.md):
- the command in flight is forgotten only once its outcome is known: terminal feedback, a
  refusal (it never ran), or a state reply that says the arm does not run it (then it is
  sent again under its own id while the goal is active, so the arm answers REPLAYED if it
  had it);
- a state reply is taken in only if it answers the current query and names the model's
  modules; anything else counts as a failed read;
- in ABORTED and HOLDING a command the arm still runs is stopped, never waited for.
"""

from __future__ import annotations

from oos import msgs
from oos.executive.domain.steps import apply_step, op_name, step_message
from oos.executive.htn import Success
from oos.executive.node.core_state import EK, CoreState, Output
from oos.executive.node.machine import Mode, Note, Wait
from oos.executive.node.progress import Command
from oos.executive.world.snapshot import differences, state_from_snapshot, world_snapshot

__all__ = ["ArmActions", "holds", "signature_refused"]


def signature_refused(ack: msgs.Ack) -> bool:
    """The arm refused the signature of a request, not the command it asked for: a wrong or
    unknown key (UNAUTHENTICATED), a key whose role is not `onboard` (FORBIDDEN), or a
    sequence number it accepted before (REPLAYED without feedback; a repeated command id's
    REPLAYED carries the first run's feedback). Sending again cannot help: the executive
    holds safe and says why."""
    codes = (msgs.ReplyCode.UNAUTHENTICATED, msgs.ReplyCode.FORBIDDEN)
    return ack.code in codes or (ack.code is msgs.ReplyCode.REPLAYED and ack.feedback is None)


def holds(snap: msgs.WorldSnapshot) -> str:
    """What the gripper holds, as a sentence."""
    if snap.grasped is None:
        return "the arm holds nothing"
    return f"the arm holds {snap.grasped[0]} by its {snap.grasped[1]} face"


class ArmActions(CoreState):
    """`_on_<action>` for every action named in `machine.ARM`."""

    def _on_proceed(self, out: list[Output], now: float, _: object) -> None:
        """Nothing of its own: `proceed` runs after every action."""

    def _on_accepted(self, out: list[Output], now: float, _: object) -> None:
        if self.arm.pending is not None:
            self.arm.pending.acked = True

    def _on_refused(self, out: list[Output], now: float, ack: msgs.Ack) -> None:
        pending = self._forget(known=False)
        why = f"{pending.id} refused: {ack.code} {ack.message}"
        self._event(out, now, EK.STEP_FAILED, why)
        if not signature_refused(ack):
            self._unsuccessful(out, now, why)
            return
        self.arm.stale = True
        if self.arm.wait is Wait.COMMAND:
            self._wait(Wait.NONE)
        self._hold(out, now, f"the arm refused the executive's signature ({why}): "
                   "the arm link's keys must be fixed")  # fmt: skip

    def _on_step_succeeded(self, out: list[Output], now: float, fb: msgs.ArmFeedback) -> None:
        pending = self._forget(known=True)
        step = step_message(pending.step)
        result = apply_step(self.ops, self.model, step)
        p = self.progress
        p.index, p.attempts = pending.index + 1, 0
        self._arm_moved(step)
        self._event(out, now, EK.STEP_SUCCEEDED, f"{pending.id} {op_name(step)}")
        if isinstance(result, Success):
            self._world(out, now)
        else:  # the arm did it; the model disagrees: read the arm, then replan
            self.arm.stale, p.replan = True, True
        if self.arm.wait is Wait.COMMAND:
            self._wait(Wait.NONE)

    def _arm_moved(self, step: msgs.Step) -> None:
        """Where a finished step left the arm: at its joints, or where its path ends (a
        position_servicer with an empty path: the arm rode along as it was)."""
        if isinstance(step, msgs.Pick | msgs.Place) and step.joints:
            self.arm_joints = step.joints
        elif isinstance(step, msgs.PositionServicer) and step.path:
            self.arm_joints = step.path[-1]

    def _on_step_failed(self, out: list[Output], now: float, fb: msgs.ArmFeedback) -> None:
        pending = self._forget(known=True)
        self.faults.record(fb.fault, self.model)
        why = f"{pending.id}: {fb.code} {fb.message}"
        self._event(out, now, EK.STEP_FAILED, why)
        self._unsuccessful(out, now, why)

    def _on_stray(self, out: list[Output], now: float, seen: tuple[str, bool]) -> None:
        """A command we no longer track still runs (or just ended): read before planning."""
        cid, ended = seen
        a = self.arm
        a.stale = True
        if ended:
            a.recent = [r for r in a.recent if r != cid]
            a.stray = None if a.stray == cid else a.stray
        else:
            a.stray = cid

    # -- stopping ------------------------------------------------------------------------
    def _on_stop_answered(self, out: list[Output], now: float, ack: msgs.Ack) -> None:
        if ack.code not in (msgs.ReplyCode.OK, msgs.ReplyCode.REPLAYED):
            self._event(out, now, Note.STOP_SENT, f"{ack.id} refused: {ack.code} {ack.message}")

    def _on_stop_ended(
        self, out: list[Output], now: float, seen: msgs.ArmFeedback | msgs.Ack
    ) -> None:
        """The stopped command ended (or never ran): read the arm to say what it holds."""
        if isinstance(seen, msgs.ArmFeedback) and seen.status is msgs.FeedbackStatus.SUCCEEDED:
            self._on_step_succeeded(out, now, seen)  # it finished before the stop took
        elif isinstance(seen, msgs.ArmFeedback):
            pending = self._forget(known=True)
            self.faults.record(seen.fault, self.model)
            self._event(out, now, EK.STEP_FAILED, f"{pending.id}: {seen.code} {seen.message}")
        else:
            pending = self._forget(known=False)
            self._event(out, now, EK.STEP_FAILED, f"{pending.id} refused: {seen.code}")
        self.arm.stop_id, self.arm.stops = None, 0
        self._read_state(out, now)

    # -- deadlines and presence ----------------------------------------------------------
    def _on_command_overdue(self, out: list[Output], now: float, _: object) -> None:
        pending = self.arm.pending
        assert pending is not None
        if now >= pending.deadline:
            self._event(out, now, EK.LINK_LOST, f"no feedback for {pending.id} by its deadline")
            self._read_state(out, now)
        elif pending.sends < self.timing.max_sends:  # no reply: the command or its reply lost
            self._resend(out, now, renew=False)
        else:  # enough: the deadline decides (a read then tells whether the arm has it)
            pending.reply_by = pending.deadline

    def _on_read_state(self, out: list[Output], now: float, _: object) -> None:
        self._read_state(out, now)

    def _on_wait_link(self, out: list[Output], now: float, _: object) -> None:
        self._wait(Wait.LINK)
        self._status(out, now)

    def _on_arm_back(self, out: list[Output], now: float, _: object) -> None:
        self.arm.stale = True
        self._wait(Wait.NONE)

    def _on_restart(self, out: list[Output], now: float, _: object) -> None:
        """Started on a state file: deadlines of the old run mean nothing, and the arm may
        have done anything meanwhile. Read it before anything else."""
        p, a = self.progress, self.arm
        busy = a.pending is not None or p.mode in (Mode.ACTIVE, Mode.PAUSED)
        if busy:
            self._event(out, now, EK.RESUMED_AFTER_RESTART, f"step {p.index} of {len(p.plan)}")
        a.stale = a.stale or busy
        a.read_id, a.read_failures = None, 0
        self._wait(Wait.NONE)

    # -- reading the arm's state ---------------------------------------------------------
    def _on_read_failed(self, out: list[Output], now: float, why: str | None) -> None:
        a = self.arm
        a.read_id = None
        a.read_failures += 1
        a.error = why or f"no answer within {self.timing.read_timeout:g} s"
        if a.read_failures < self.timing.max_reads:
            self._wait(Wait.BACKOFF, now + self.timing.backoff(a.read_failures))
            self._status(out, now)
            return
        reason = f"cannot read the arm's state ({a.read_failures} tries): {a.error}"
        a.read_failures = 0
        self._wait(Wait.NONE)
        if a.pending is not None:  # no longer tracked: the arm's BUSY would tell if it runs
            a.stray = self._forget(known=False).id
        if self.progress.report:
            self.progress.report = False
            self._event(out, now, Note.ARM_HOLDS, f"last known: {holds(self._snapshot())}")
        if self.progress.mode in (Mode.ACTIVE, Mode.PAUSED):
            self._hold(out, now, reason)
        else:
            self._event(out, now, Note.SAFE_HOLD, reason)

    def _on_reconcile(self, out: list[Output], now: float, reply: msgs.StateReply) -> None:
        """Take in the arm's truth, then decide about the command in flight (docstring)."""
        a, p = self.arm, self.progress
        theirs = {m.id for m in reply.world.modules}
        if theirs != set(self.model.specs):
            other = sorted(theirs ^ set(self.model.specs))
            self._on_read_failed(out, now, f"the arm's state names other modules: {other}")
            return
        try:
            model = state_from_snapshot(self.model, reply.world)
        except ValueError as e:
            self._on_read_failed(out, now, f"the arm's state cannot be taken in: {e}")
            return
        a.read_id, a.read_failures, a.stale = None, 0, False
        self._wait(Wait.NONE)
        changes = differences(self.model, reply.world)
        for f in reply.world.faults:
            self.faults.record(f, model)
        self.model = model
        if reply.arm.joints:  # an arm that reports no joints leaves the ones known
            self.arm_joints = reply.arm.joints
        if changes:
            self._event(out, now, EK.WORLD_RECONCILED, "; ".join(changes))
            self._world(out, now)
            p.replan = p.replan or p.mode in (Mode.ACTIVE, Mode.PAUSED)
        if not self._decide_pending(out, now, reply.busy):
            return
        if reply.busy is not None:  # the arm runs a command that is not ours in flight
            a.stray = reply.busy
            self._on_read_failed(out, now, f"the arm is busy with {reply.busy}")
            return
        a.stray = None
        if p.report:
            p.report = False
            self._event(out, now, Note.ARM_HOLDS, holds(reply.world))

    def _decide_pending(self, out: list[Output], now: float, busy: str | None) -> bool:
        """After a read: wait for, stop, resend or forget the command in flight. False when
        that settled what to do next."""
        a, p, t = self.arm, self.progress, self.timing
        pending = a.pending
        if pending is None:
            return True
        if busy == pending.id:
            a.stray = None
            if p.mode in (Mode.ABORTED, Mode.HOLDING):
                if a.stops < t.max_stops:
                    self._send_stop(out, now)
                    return False
                self._event(out, now, Note.SAFE_HOLD, f"the arm did not stop {pending.id}")
                a.stray = self._forget(known=False).id
                return False
            pending.acked = True
            if now >= pending.deadline:
                pending.overruns += 1
                if pending.overruns > t.max_overruns:
                    self._hold(out, now, f"{pending.id} overran its deadline {t.max_overruns}"
                               " times and still runs: stopped")  # fmt: skip
                    return False
                pending.deadline = now + t.step_timeout
            self._wait(Wait.COMMAND)
            self._status(out, now)
            return False
        if p.mode in (Mode.ACTIVE, Mode.PAUSED) and (pending.acked or pending.sends < t.max_sends):
            self._resend(out, now, renew=True)  # lost on the way, or its outcome was
            return False
        if p.mode in (Mode.ACTIVE, Mode.PAUSED):  # never answered, never ran: count it
            self._forget(known=False)
            self._unsuccessful(out, now, f"{pending.id}: no reply in {pending.sends} sends")
            return False
        self._forget(known=False)  # not running; the model is the arm's truth now
        return True

    def _forget(self, known: bool) -> Command:
        """Drops the command in flight; `known`: its outcome was seen (else a late word
        about it is a stray)."""
        pending = self.arm.pending
        assert pending is not None
        self.arm.pending = None
        if not known:
            self.arm.recent = [*self.arm.recent[-15:], pending.id]
        return pending

    def _snapshot(self) -> msgs.WorldSnapshot:
        return world_snapshot(self.model)
