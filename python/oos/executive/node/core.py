"""The executive's decisions, free of Zenoh and of the clock (docs/domain.md#replanning).

`ExecutiveCore` takes inputs (telecommands, arm acks and feedback, link changes, arm state
replies, ticks, each with the time it arrived) and returns outputs (commands to dispatch,
state queries, telemetry). Given the same inputs in the same order it makes the same
decisions, which is what lets `oos replay --verify` re-run a recorded session offline. The
Zenoh node (`executive_node`) only moves bytes in and out.

Rules, in short:
- a goal is planned at once; no plan -> the reply says INFEASIBLE and the state is
  holding_safe with the reason;
- steps go out one at a time with ids `<goal>/<n>` (n counts dispatches, so a retry of the same
  step after a replan gets a new id, and a resend of the same command keeps its id);
- success -> the step is applied to the model; failure -> the fault is recorded in the
  model (a jammed lock, an ungraspable face), the arm's state is read, and the executive
  replans from it; no plan -> holding_safe;
- arm link lost (liveliness gone, or no terminal feedback by the deadline) -> waiting_link,
  plan kept, nothing dispatched; when the arm is back, read its state, reconcile, replan.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import msgspec

from oos import msgs
from oos.executive.domain.kinematics import Kinematics
from oos.executive.domain.operators import Operators
from oos.executive.domain.planner import plan_goals
from oos.executive.domain.steps import apply_step, op_name, step_message
from oos.executive.htn.engine import Limits, Success
from oos.executive.node.faults import FaultAwareKinematics, KnownFaults
from oos.executive.scenario.goals import goal_from_placement, goal_problems
from oos.executive.world.snapshot import differences, state_from_snapshot, world_snapshot
from oos.executive.world.state import WorldState

S = msgs.ExecState
ARM = "worker"
STATE_RETRY_S = 1.0  # ask the arm for its state again when a query got no answer


@dataclass
class Dispatch:
    """Send `command` to the arm."""

    command: msgs.ArmCommand


@dataclass
class QueryArmState:
    """Ask the arm for its ground truth (answer with `on_arm_state`)."""


@dataclass
class Publish:
    """Publish telemetry (`Status`, `Plan`, `Event` or `WorldTelemetry`)."""

    message: msgs.Status | msgs.Plan | msgs.Event | msgs.WorldTelemetry


Output = Dispatch | QueryArmState | Publish


@dataclass
class Progress:
    """Everything about the current goal that must survive a restart."""

    goal_id: str | None = None
    goals: list[dict[str, Any]] = field(default_factory=list)
    plan: list[dict[str, Any]] = field(default_factory=list)
    index: int = 0
    dispatches: int = 0
    replans: int = 0
    state: str = S.IDLE
    detail: str = ""
    pending: dict[str, Any] | None = None  # the ArmCommand in flight, as builtins
    paused: bool = False


class ExecutiveCore:
    """The executive's state machine. Not thread-safe: one caller feeds it inputs in order."""

    def __init__(
        self,
        model: WorldState,
        kin: Kinematics,
        scenario: str = "",
        step_timeout: float = 30.0,
        plan_limits: Limits | None = None,
    ) -> None:
        self.model = model
        self.faults = KnownFaults()
        self.kin = FaultAwareKinematics(kin, self.faults)
        self.ops = Operators(self.kin)
        self.scenario = scenario
        self.step_timeout = step_timeout
        self.plan_limits = plan_limits or Limits()
        self.progress = Progress()
        self.seq = 0
        self.arm_up = False
        self.ground_up = False
        self.reconcile_pending = False  # a state query is out; on_arm_state reconciles
        self._state_asked_at = float("-inf")
        self.on_change: Callable[[], None] | None = None  # persistence hook

    # -- inputs --------------------------------------------------------------------------
    def on_telecommand(self, tc: msgs.Telecommand, now: float) -> tuple[msgs.Ack, list[Output]]:
        """A telecommand from the ground: the coded reply and what to do."""
        out: list[Output] = []
        if isinstance(tc, msgs.Goal):
            ack = self._goal(tc, now, out)
        elif isinstance(tc, msgs.Pause):
            ack = self._pause(tc, now, out)
        elif isinstance(tc, msgs.Resume):
            ack = self._resume(tc, now, out)
        else:
            ack = self._abort(tc, now, out)
        kind = msgs.EventKind.TC_ACCEPTED if ack.ok else msgs.EventKind.TC_REJECTED
        self._event(
            out, now, kind, f"{type(tc).__name__.lower()} {tc.id}: {ack.code} {ack.message}"
        )
        self._changed()
        return ack, out

    def on_ack(self, command_id: str, ack: msgs.Ack, now: float) -> list[Output]:
        """The arm's reply to a dispatched command."""
        out: list[Output] = []
        pending = self.progress.pending
        if pending is None or pending["id"] != command_id:
            return out
        if ack.code == msgs.ReplyCode.OK:
            return out  # feedback follows
        if ack.code == msgs.ReplyCode.REPLAYED and ack.feedback is not None:
            return self.on_feedback(ack.feedback, now)
        if ack.code == msgs.ReplyCode.BUSY:
            self._set(out, now, S.WAITING_LINK, "arm busy with another command; reading its state")
            self.progress.pending = None
            self._read_arm_state(out, now)
            return out
        # Rejected as impossible, or too late: the model is wrong somewhere. Read and replan.
        self._event(
            out, now, msgs.EventKind.STEP_FAILED, f"{command_id} rejected: {ack.code} {ack.message}"
        )
        self.progress.pending = None
        self._read_arm_state(out, now)
        self._changed()
        return out

    def on_feedback(self, fb: msgs.ArmFeedback, now: float) -> list[Output]:
        """Feedback from the arm; only the terminal one of the pending command matters."""
        out: list[Output] = []
        pending = self.progress.pending
        if pending is None or fb.id != pending["id"] or not fb.terminal:
            return out
        step = step_message(pending["step"])
        self.progress.pending = None
        if fb.status == msgs.FeedbackStatus.SUCCEEDED:
            result = apply_step(self.ops, self.model, step)
            self.progress.index += 1
            self._event(out, now, msgs.EventKind.STEP_SUCCEEDED, f"{fb.id} {op_name(step)}")
            if not isinstance(result, Success):  # the arm did it; our model disagrees: read it
                self._read_arm_state(out, now)
            else:
                self._world(out, now)
                self._next(out, now)
        else:
            self.faults.record(fb.fault, self.model)
            self._event(out, now, msgs.EventKind.STEP_FAILED, f"{fb.id}: {fb.code} {fb.message}")
            self._read_arm_state(out, now)
        self._changed()
        return out

    def on_arm_state(self, reply: msgs.StateReply, now: float) -> list[Output]:
        """The arm's ground truth: reconcile the model with it, then replan."""
        out: list[Output] = []
        if not self.reconcile_pending:
            return out
        self.reconcile_pending = False
        if (
            reply.busy is not None
            and self.progress.pending
            and reply.busy == self.progress.pending["id"]
        ):
            return out  # still running: its feedback will come
        for f in reply.world.faults:
            self.faults.record(f, self.model)
        changes = differences(self.model, reply.world)
        if changes:
            self.model = state_from_snapshot(self.model, reply.world)
            self._event(out, now, msgs.EventKind.WORLD_RECONCILED, "; ".join(changes))
            self._world(out, now)
        if self.progress.goal_id is not None and self.progress.state not in (S.DONE, S.ABORTED):
            self.progress.pending = None
            self._replan(out, now, "after reading the arm's state")
        self._changed()
        return out

    def on_link(self, node: str, up: bool, now: float) -> list[Output]:
        """A liveliness change of the arm (`arm-worker`) or the ground (`ground`)."""
        out: list[Output] = []
        if node == "ground":
            if up != self.ground_up:
                self.ground_up = up
                kind = msgs.EventKind.LINK_RESTORED if up else msgs.EventKind.LINK_LOST
                self._event(
                    out,
                    now,
                    kind,
                    "ground link " + ("restored" if up else "lost: telemetry buffered"),
                )
                self._status(out, now)
            return out
        if node != f"arm-{ARM}" or up == self.arm_up:
            return out
        self.arm_up = up
        if not up:
            self._event(out, now, msgs.EventKind.LINK_LOST, "arm liveliness token gone")
            if self.progress.state in (S.EXECUTING, S.PLANNING):
                self._set(out, now, S.WAITING_LINK, "arm link lost; plan kept")
        else:
            self._event(out, now, msgs.EventKind.LINK_RESTORED, "arm is back; reading its state")
            if self.progress.goal_id is not None and self.progress.state == S.WAITING_LINK:
                self._read_arm_state(out, now)
            elif self.progress.pending is None and self.progress.state == S.EXECUTING:
                self._next(out, now)
        self._changed()
        return out

    def overdue(self, now: float) -> bool:
        """The command in flight is past its deadline while executing: a tick acts now."""
        pending = self.progress.pending
        return (
            pending is not None and now > pending["deadline"] and self.progress.state == S.EXECUTING
        )

    def on_tick(self, now: float) -> list[Output]:
        """Periodic: deadlines, and a status heartbeat."""
        out: list[Output] = []
        pending = self.progress.pending
        if pending is not None and self.overdue(now):
            self._event(
                out,
                now,
                msgs.EventKind.LINK_LOST,
                f"no feedback for {pending['id']} by its deadline",
            )
            self._set(out, now, S.WAITING_LINK, "no feedback by the deadline; plan kept")
            self._read_arm_state(out, now)
            self._changed()
        elif self.reconcile_pending and self.arm_up and now - self._state_asked_at > STATE_RETRY_S:
            self._read_arm_state(out, now)  # the last query got no answer: ask again
        self._status(out, now)
        return out

    def on_start(self, now: float) -> list[Output]:
        """After a restart with a persisted goal: resend the command in flight (same id: the
        arm answers REPLAYED if it already ran it) or continue with the next step."""
        out: list[Output] = []
        p = self.progress
        if p.goal_id is None or p.state in (S.DONE, S.ABORTED, S.IDLE):
            self._status(out, now)
            return out
        self._event(
            out, now, msgs.EventKind.RESUMED_AFTER_RESTART, f"step {p.index} of {len(p.plan)}"
        )
        if p.pending is not None:
            out.append(Dispatch(_command(p.pending)))
        elif p.state == S.EXECUTING:
            self._next(out, now)
        self._status(out, now)
        return out

    # -- decisions -----------------------------------------------------------------------
    def _goal(self, tc: msgs.Goal, now: float, out: list[Output]) -> msgs.Ack:
        if self.progress.goal_id is not None and self.progress.state not in (
            S.DONE,
            S.ABORTED,
            S.HOLDING_SAFE,
        ):
            return msgs.Ack(
                id=tc.id,
                code=msgs.ReplyCode.BUSY,
                message=f"goal {self.progress.goal_id} is running",
            )
        goals = tuple(goal_from_placement(p) for p in tc.placements)
        problems = goal_problems(self.model, goals)
        if problems:
            i, fieldname, why = problems[0]
            return msgs.Ack(
                id=tc.id,
                code=msgs.ReplyCode.VALIDATION_ERROR,
                message=f"placements[{i}].{fieldname}: {why}",
            )
        self.progress = Progress(
            goal_id=tc.id, goals=[msgspec.to_builtins(p) for p in tc.placements]
        )
        self._replan(out, now, "new goal")
        if self.progress.state == S.HOLDING_SAFE:
            return msgs.Ack(id=tc.id, code=msgs.ReplyCode.INFEASIBLE, message=self.progress.detail)
        return msgs.Ack(
            id=tc.id, code=msgs.ReplyCode.OK, message=f"plan of {len(self.progress.plan)} steps"
        )

    def _pause(self, tc: msgs.Pause, now: float, out: list[Output]) -> msgs.Ack:
        if self.progress.state not in (S.EXECUTING, S.WAITING_LINK):
            return msgs.Ack(
                id=tc.id,
                code=msgs.ReplyCode.INFEASIBLE,
                message=f"nothing to pause ({self.progress.state})",
            )
        self.progress.paused = True
        self._set(out, now, S.PAUSED, "paused by the ground; the step in flight finishes")
        return msgs.Ack(id=tc.id, code=msgs.ReplyCode.OK)

    def _resume(self, tc: msgs.Resume, now: float, out: list[Output]) -> msgs.Ack:
        if self.progress.state != S.PAUSED:
            return msgs.Ack(
                id=tc.id,
                code=msgs.ReplyCode.INFEASIBLE,
                message=f"not paused ({self.progress.state})",
            )
        self.progress.paused = False
        self._set(out, now, S.EXECUTING, "resumed")
        if self.progress.pending is None:
            self._next(out, now)
        return msgs.Ack(id=tc.id, code=msgs.ReplyCode.OK)

    def _abort(self, tc: msgs.Abort, now: float, out: list[Output]) -> msgs.Ack:
        if self.progress.goal_id is None or self.progress.state in (S.DONE, S.ABORTED):
            return msgs.Ack(id=tc.id, code=msgs.ReplyCode.INFEASIBLE, message="no goal to abort")
        self._event(out, now, msgs.EventKind.GOAL_ABORTED, f"goal {self.progress.goal_id} aborted")
        self._set(out, now, S.ABORTED, "aborted by the ground; the step in flight finishes")
        return msgs.Ack(id=tc.id, code=msgs.ReplyCode.OK)

    def _replan(self, out: list[Output], now: float, why: str) -> None:
        p = self.progress
        placements = msgspec.convert(p.goals, list[msgs.Placement])
        goals = tuple(goal_from_placement(g) for g in placements)
        scratch = state_from_snapshot(self.model, world_snapshot(self.model))
        outcome = plan_goals(scratch, goals, self.kin, self.plan_limits)
        if p.plan:
            p.replans += 1
            self._event(out, now, msgs.EventKind.REPLAN, why)
        if outcome.steps is None:
            p.plan, p.index = [], 0
            self._event(out, now, msgs.EventKind.NO_PLAN, outcome.failure or "no plan")
            self._set(out, now, S.HOLDING_SAFE, f"no plan exists: {outcome.failure}")
            return
        p.plan, p.index = outcome.steps, 0
        plan = msgs.Plan(
            scenario=self.scenario,
            goal_id=p.goal_id,
            seq=self._seq(),
            planner=msgs.PlannerStats(
                time_ms=round(outcome.time_ms, 3), expansions=outcome.expansions
            ),
            steps=tuple(step_message(s) for s in outcome.steps),
        )
        out.append(Publish(plan))
        self._event(
            out,
            now,
            msgs.EventKind.PLAN_READY,
            f"{len(p.plan)} steps, {outcome.expansions} expansions",
        )
        if p.paused:
            self._set(out, now, S.PAUSED, "plan ready; paused")
        elif self.arm_up:
            self._set(out, now, S.EXECUTING, "")
            self._next(out, now)
        else:
            self._set(out, now, S.WAITING_LINK, "plan ready; waiting for the arm")

    def _next(self, out: list[Output], now: float) -> None:
        p = self.progress
        if p.state == S.ABORTED or p.paused:
            return
        if p.index >= len(p.plan):
            self._event(out, now, msgs.EventKind.GOAL_DONE, f"goal {p.goal_id} reached")
            self._set(out, now, S.DONE, f"{len(p.plan)} steps, {p.replans} replans")
            return
        if not self.arm_up:
            self._set(out, now, S.WAITING_LINK, "waiting for the arm")
            return
        p.dispatches += 1
        cmd = msgs.ArmCommand(
            id=f"{p.goal_id}/{p.dispatches}",
            deadline=now + self.step_timeout,
            step=step_message(p.plan[p.index]),
        )
        p.pending = msgspec.to_builtins(cmd)
        out.append(Dispatch(cmd))  # first: "step_started" then means "sent"
        self._event(
            out,
            now,
            msgs.EventKind.STEP_STARTED,
            f"{cmd.id}: step {p.index + 1}/{len(p.plan)} {p.plan[p.index]['op']}",
        )
        self._status(out, now)

    def _read_arm_state(self, out: list[Output], now: float) -> None:
        """Asks the arm for its ground truth; `on_arm_state` reconciles when it answers."""
        self.reconcile_pending = True
        self._state_asked_at = now
        out.append(QueryArmState())

    # -- telemetry -----------------------------------------------------------------------
    def _seq(self) -> int:
        self.seq += 1
        return self.seq

    def _set(self, out: list[Output], now: float, state: str, detail: str) -> None:
        self.progress.state, self.progress.detail = state, detail
        self._status(out, now)

    def status(self, now: float) -> msgs.Status:
        """The current status (with a fresh sequence number)."""
        p = self.progress
        current = step_message(p.plan[p.index]) if p.index < len(p.plan) else None
        links = {
            "arm-worker": msgs.LinkState.UP if self.arm_up else msgs.LinkState.DOWN,
            "ground": msgs.LinkState.UP if self.ground_up else msgs.LinkState.DOWN,
        }
        return msgs.Status(
            seq=self._seq(),
            time=now,
            state=msgs.ExecState(p.state),
            goal_id=p.goal_id,
            step_index=min(p.index, len(p.plan)),
            step_total=len(p.plan),
            current_step=current,
            replans=p.replans,
            links=links,
            detail=p.detail,
        )

    def _status(self, out: list[Output], now: float) -> None:
        out.append(Publish(self.status(now)))

    def _event(self, out: list[Output], now: float, kind: str, message: str) -> None:
        out.append(
            Publish(
                msgs.Event(
                    seq=self._seq(),
                    time=now,
                    kind=kind,
                    message=message,
                    goal_id=self.progress.goal_id,
                )
            )
        )

    def _world(self, out: list[Output], now: float) -> None:
        out.append(
            Publish(
                msgs.WorldTelemetry(
                    seq=self._seq(),
                    time=now,
                    world=world_snapshot(self.model, self.faults.messages()),
                )
            )
        )

    def _changed(self) -> None:
        if self.on_change is not None:
            self.on_change()


def _command(raw: dict[str, Any]) -> msgs.ArmCommand:
    return msgspec.convert(raw, msgs.ArmCommand)
