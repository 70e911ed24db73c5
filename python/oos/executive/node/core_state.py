"""The executive core's state and the steps its actions share: read the arm, dispatch,
resend, stop, back off, hold safe, plan, and `proceed` (the one place that decides what to
send next). Outputs are returned, never carried out here (docs/executive.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import msgspec

from oos import msgs
from oos.executive.domain.kinematics import Kinematics
from oos.executive.domain.motion import MotionPlanner, motion_for
from oos.executive.domain.operators import Operators
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import step_message
from oos.executive.htn.engine import Limits
from oos.executive.node.faults import FaultAwareKinematics, KnownFaults
from oos.executive.node.machine import Mode, Note, Timing, Wait, wire_state
from oos.executive.node.progress import ArmSide, Command, Progress
from oos.executive.scenario.goals import goal_from_placement
from oos.executive.world.snapshot import state_from_snapshot, world_snapshot
from oos.executive.world.state import WorldState

ARM = msgs.WORKER_ARM
ARM_NODE = msgs.ARM_NODE
GROUND_NODE = msgs.GROUND_NODE
MAX_TEXT = 500
"""Longest event message or status detail (characters): a peer's text is cut to it."""
EK = msgs.EventKind


@dataclass
class Dispatch:
    """Send `command` to the arm."""

    command: msgs.ArmCommand


@dataclass
class QueryArmState:
    """Ask the arm for its ground truth (the answer comes back as a `state` input)."""

    request: msgs.StateRequest = field(default_factory=msgs.StateRequest)


@dataclass
class StopArm:
    """Ask the arm to stop a command at its next safe standstill."""

    stop: msgs.ArmStop


@dataclass
class Publish:
    """Publish telemetry (`Status`, `Plan`, `Event` or `WorldTelemetry`)."""

    message: msgs.Status | msgs.Plan | msgs.Event | msgs.WorldTelemetry


Output = Dispatch | QueryArmState | StopArm | Publish


def cut(text: str) -> str:
    """`text` within MAX_TEXT characters."""
    return text if len(text) <= MAX_TEXT else text[: MAX_TEXT - 3] + "..."


class CoreState:
    """Fields of the core and the steps shared by its actions (`ExecutiveCore`)."""

    def __init__(
        self,
        model: WorldState,
        kin: Kinematics,
        scenario: str,
        timing: Timing,
        plan_limits: Limits | None,
    ) -> None:
        self.model = model
        self.faults = KnownFaults()
        self.kin = FaultAwareKinematics(kin, self.faults)
        self.ops = Operators(self.kin)
        self.scenario = scenario
        self.timing = timing
        self.plan_limits = plan_limits or Limits()
        self.motion: MotionPlanner | None = motion_for(kin)
        """Plans every step's arm path when the kinematics have a real arm (`domain.motion`)."""
        self.arm_joints: tuple[float, ...] = ()
        """The arm's joints as last known (its state, or a step it finished): where the next
        plan's first motion starts (empty: stowed). Not persisted: a restart reads the arm."""
        self.progress = Progress()
        self.arm = ArmSide()
        self.insecure = False
        """Set for an executive that accepts unsigned telecommands (`oos exec --insecure`):
        every status says so. A setting of the run, not state: never persisted."""
        self.seq = 0
        self.arm_ids = 0
        self.reads = 0
        # Presence, observed (not persisted): the arm counts as lost until it is seen.
        self.arm_present = False
        self.arm_lost = True
        self.arm_down_since: float | None = None
        self.ground_present = False
        self.last_status_at = float("-inf")

    # -- what the ground sees ------------------------------------------------------------
    @property
    def state(self) -> msgs.ExecState:
        return wire_state(self.progress.mode, self.arm.wait, self.arm_lost)

    def _seq(self) -> int:
        self.seq += 1
        return self.seq

    def status(self, now: float) -> msgs.Status:
        """The current status, with a fresh sequence number."""
        p = self.progress
        current = step_message(p.plan[p.index]) if p.index < len(p.plan) else None
        up, down = msgs.LinkState.UP, msgs.LinkState.DOWN
        links = {ARM_NODE: up if self.arm_present else down,
                 GROUND_NODE: up if self.ground_present else down}  # fmt: skip
        return msgs.Status(
            seq=self._seq(), time=now, state=self.state, goal_id=p.goal_id,
            step_index=min(p.index, len(p.plan)), step_total=len(p.plan),
            current_step=current, replans=p.replans, links=links, detail=p.detail,
            insecure=self.insecure,
        )  # fmt: skip

    def _status(self, out: list[Output], now: float) -> None:
        out.append(Publish(self.status(now)))
        self.last_status_at = now

    def _event(self, out: list[Output], now: float, kind: str, message: str) -> None:
        event = msgs.Event(
            seq=self._seq(), time=now, kind=kind, message=cut(message),
            goal_id=self.progress.goal_id,
        )  # fmt: skip
        out.append(Publish(event))

    def _world(self, out: list[Output], now: float) -> None:
        snap = world_snapshot(self.model, self.faults.messages())
        out.append(Publish(msgs.WorldTelemetry(seq=self._seq(), time=now, world=snap)))

    def _set_mode(self, out: list[Output], now: float, mode: Mode, detail: str) -> None:
        self.progress.mode, self.progress.detail = mode, cut(detail)
        self._status(out, now)

    def _hold(self, out: list[Output], now: float, reason: str) -> None:
        """Holding safe with `reason`; a command still running on the arm is stopped."""
        self._event(out, now, Note.SAFE_HOLD, reason)
        self._set_mode(out, now, Mode.HOLDING, reason)
        if self.arm.pending is not None and self.arm.wait in (Wait.COMMAND, Wait.NONE):
            self._send_stop(out, now)

    # -- talking to the arm --------------------------------------------------------------
    def _wait(self, wait: Wait, timer: float | None = None) -> None:
        self.arm.wait, self.arm.timer = wait, timer

    def _arm_id(self, kind: str = "") -> str:
        self.arm_ids += 1
        return f"{self.progress.goal_id or 'exec'}/{kind}{self.arm_ids}"

    def _read_state(self, out: list[Output], now: float) -> None:
        """Ask the arm for its ground truth (when it is there; else wait for it)."""
        self.arm.stale = True
        if not self.arm_present:
            self._wait(Wait.LINK if self.arm_lost else Wait.NONE)
            return
        self.reads += 1
        self.arm.read_id = f"q{self.reads}"
        self._wait(Wait.READ, now + self.timing.read_timeout)
        out.append(QueryArmState(msgs.StateRequest(id=self.arm.read_id)))
        self._status(out, now)

    def _send_stop(self, out: list[Output], now: float) -> None:
        """Ask the arm to stop the command in flight; its terminal feedback is awaited."""
        pending = self.arm.pending
        assert pending is not None
        if not self.arm_present:
            self._wait(Wait.LINK if self.arm_lost else Wait.NONE)
            return
        stop = msgs.ArmStop(id=self._arm_id("stop-"), command=pending.id)
        self.arm.stops += 1
        self.arm.stop_id = stop.id
        self._wait(Wait.STOP, now + self.timing.stop_timeout)
        out.append(StopArm(stop))
        self._event(out, now, Note.STOP_SENT, f"{stop.id}: stop {pending.id}")

    def _dispatch(self, out: list[Output], now: float) -> None:
        """Send the plan's next step under a new id."""
        p, t = self.progress, self.timing
        cid = self._arm_id()
        deadline = now + t.step_timeout
        pending = Command(
            id=cid, index=p.index, step=p.plan[p.index], arm_deadline=deadline + t.clock_tolerance,
            deadline=deadline, reply_by=now + t.reply_timeout,
        )  # fmt: skip
        command = self._message(pending)  # before anything changes: it may not be valid
        self.arm.pending, self.arm.stops = pending, 0
        self._wait(Wait.COMMAND)
        out.append(Dispatch(command))  # first: "step_started" then means "sent"
        step = p.plan[p.index]["op"]
        self._event(out, now, EK.STEP_STARTED, f"{cid}: step {p.index + 1}/{len(p.plan)} {step}")
        self._status(out, now)

    def _resend(self, out: list[Output], now: float, renew: bool) -> None:
        """Send the command in flight again under its own id (the arm answers REPLAYED if it
        has it); `renew` gives it a fresh deadline (after the arm said it is not running it)."""
        pending = self.arm.pending
        assert pending is not None
        t = self.timing
        if renew:
            pending.deadline = now + t.step_timeout
            pending.arm_deadline = pending.deadline + t.clock_tolerance
            pending.acked = False
        pending.sends += 1
        pending.reply_by = now + t.reply_timeout
        self._wait(Wait.COMMAND)
        out.append(Dispatch(self._message(pending)))
        self._event(out, now, Note.COMMAND_RESENT, f"{pending.id} sent again ({pending.sends})")

    @staticmethod
    def _message(pending: Command) -> msgs.ArmCommand:
        step = step_message(pending.step)
        return msgs.ArmCommand(id=pending.id, deadline=pending.arm_deadline, step=step)

    def _unsuccessful(self, out: list[Output], now: float, reason: str) -> None:
        """A refused or failed command: read the arm and replan after a backoff, or hold safe
        once `max_attempts` in a row have failed."""
        p, a = self.progress, self.arm
        a.stale = True
        if p.mode is not Mode.ACTIVE:
            p.replan = p.replan or p.mode is Mode.PAUSED
            if a.wait is Wait.COMMAND:
                self._wait(Wait.NONE)
            return
        p.attempts += 1
        p.replan = True
        if p.attempts >= self.timing.max_attempts:
            self._wait(Wait.NONE)
            self._hold(out, now, f"{p.attempts} unsuccessful attempts in a row; last: {reason}")
        elif a.wait in (Wait.COMMAND, Wait.NONE):
            self._wait(Wait.BACKOFF, now + self.timing.backoff(p.attempts))
            self._status(out, now)

    # -- deciding what to send -----------------------------------------------------------
    def _proceed(self, out: list[Output], now: float) -> None:
        """With nothing awaited: read the arm if needed, then (active goal only) plan and
        dispatch the next step, or finish."""
        p, a = self.progress, self.arm
        if a.wait is not Wait.NONE:
            return
        need_read = a.pending is not None or p.report or (p.mode is Mode.ACTIVE and a.stale)
        if not self.arm_present:
            if self.arm_lost and (need_read or p.mode is Mode.ACTIVE):
                self._wait(Wait.LINK)
                self._status(out, now)
            return
        if need_read:
            self._read_state(out, now)
            return
        if p.mode is not Mode.ACTIVE:
            return
        if p.replan:
            self._replan(out, now, "after reading the arm's state")
            if p.mode is not Mode.ACTIVE:
                return
        if p.index >= len(p.plan):
            self._event(out, now, EK.GOAL_DONE, f"goal {p.goal_id} reached")
            self._set_mode(out, now, Mode.DONE, f"{len(p.plan)} steps, {p.replans} replans")
            return
        self._dispatch(out, now)

    def _replan(self, out: list[Output], now: float, why: str) -> None:
        """Plan the goal from the model: a new plan, or holding safe when there is none."""
        p = self.progress
        p.replan = False
        if p.plan:
            if p.replans >= self.timing.max_replans:
                self._hold(out, now, f"{p.replans} replans for this goal; giving up")
                return
            p.replans += 1
            self._event(out, now, EK.REPLAN, why)
        placements = msgspec.convert(p.goals, list[msgs.Placement])
        goals = tuple(goal_from_placement(g) for g in placements)
        scratch = state_from_snapshot(self.model, world_snapshot(self.model))
        outcome = plan_goals(
            scratch, goals, self.kin, self.plan_limits, motion=self.motion, joints=self.arm_joints
        )
        if outcome.steps is None:
            p.plan, p.index = [], 0
            self._event(out, now, EK.NO_PLAN, outcome.failure or "no plan")
            self._set_mode(out, now, Mode.HOLDING, f"no plan exists: {outcome.failure}")
            return
        p.plan, p.index = outcome.steps, 0
        stats = msgs.PlannerStats(
            time_ms=round(outcome.time_ms, 3),
            expansions=outcome.expansions,
            motion_ms=round(outcome.motion_ms, 3),
        )
        steps = tuple(step_message(s) for s in outcome.steps)
        out.append(Publish(msgs.Plan(
            scenario=self.scenario, goal_id=p.goal_id, seq=self._seq(), planner=stats, steps=steps
        )))  # fmt: skip
        self._event(
            out, now, EK.PLAN_READY, f"{len(p.plan)} steps, {outcome.expansions} expansions"
        )

    # -- time ----------------------------------------------------------------------------
    def _timer(self) -> float | None:
        """The deadline of the current wait (None for NONE and LINK)."""
        a = self.arm
        if a.wait is Wait.COMMAND:
            return a.pending.timer() if a.pending is not None else None
        return a.timer if a.wait in (Wait.READ, Wait.BACKOFF, Wait.STOP) else None

    def _loss_due(self) -> float | None:
        """When the arm's absence starts to count as a loss (None: it is there, or lost)."""
        if self.arm_present or self.arm_lost or self.arm_down_since is None:
            return None
        return self.arm_down_since + self.timing.link_debounce

    def wake_at(self) -> float:
        """The earliest time a tick has something to do (a deadline, the end of a liveliness
        debounce, a heartbeat); +inf when nothing is due."""
        times = [t for t in (self._timer(), self._loss_due()) if t is not None]
        if self.ground_present:
            times.append(self.last_status_at + self.timing.heartbeat)
        return min(times, default=float("inf"))
