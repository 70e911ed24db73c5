"""The actions of the telecommand table (`machine.TELECOMMANDS`), and the memory of answered
telecommand ids that makes every telecommand idempotent.

Rules (docs/executive.md):
- a telecommand id is answered once: a resend (same id, same content) gets REPLAYED with the
  first answer in its message; the same id with other content is a VALIDATION_ERROR. The
  last `TcMemory.LIMIT` ids are remembered, in the state file, across restarts;
- a goal is accepted only when no command of ours may still run on the arm (BUSY until its
  outcome is known), so a new goal never replaces progress under a running step;
- arm command ids are `<goal id>/<n>` with `n` counting every command and stop of the
  executive's life, so a goal id used again (once forgotten) cannot give an id the arm has
  run.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import msgspec

from oos import msgs
from oos.executive.node.core_state import EK, CoreState, Output
from oos.executive.node.machine import Mode, Wait
from oos.executive.node.progress import Progress
from oos.executive.scenario.goals import goal_from_placement, goal_problems

__all__ = ["GoalActions", "TcMemory", "digest"]

C = msgs.ReplyCode
Answer = tuple[str, str, str]
"""(digest of the telecommand, reply code, reply message)."""


def digest(tc: msgs.Telecommand) -> str:
    """What identifies a telecommand's content (its encoding without `auth`): a resend after
    a lost reply carries a new signature (a new sequence number) but is the same command."""
    return hashlib.sha256(msgs.encode(msgspec.structs.replace(tc, auth=None))).hexdigest()[:32]


class TcMemory:
    """Answered telecommand ids, oldest first; `new` holds those not yet in the state file."""

    LIMIT = 1024

    def __init__(self) -> None:
        self.answers: OrderedDict[str, Answer] = OrderedDict()
        self.new: list[tuple[str, Answer]] = []

    def recall(self, tc_id: str) -> Answer | None:
        return self.answers.get(tc_id)

    def remember(self, tc_id: str, answer: Answer) -> None:
        self.answers[tc_id] = answer
        self.new.append((tc_id, answer))
        while len(self.answers) > self.LIMIT:
            self.answers.popitem(last=False)

    def take_new(self) -> list[tuple[str, Answer]]:
        """The answers remembered since the last call (for the state file)."""
        new, self.new = self.new, []
        return new


class GoalActions(CoreState):
    """`_on_<action>` for every action named in `machine.TELECOMMANDS`; each returns the Ack."""

    def _answer_repeat(self, tc: msgs.Telecommand, first: Answer) -> msgs.Ack:
        if first[0] != digest(tc):
            return msgs.Ack(
                id=tc.id, code=C.VALIDATION_ERROR,
                message=f"`id` {tc.id!r} was used before for another telecommand",
            )  # fmt: skip
        return msgs.Ack(id=tc.id, code=C.REPLAYED, message=f"{first[1]}: {first[2]}".rstrip(": "))

    def _on_refuse(self, out: list[Output], now: float, tc: msgs.Telecommand) -> msgs.Ack:
        p = self.progress
        if isinstance(tc, msgs.Pause):
            why = f"nothing to pause ({self.state})"
        elif isinstance(tc, msgs.Resume):
            why = f"not paused ({self.state})"
        else:
            why = "no goal to abort" if p.goal_id is None else f"goal {p.goal_id} is {p.mode}"
        return msgs.Ack(id=tc.id, code=C.INFEASIBLE, message=why)

    def _on_busy(self, out: list[Output], now: float, tc: msgs.Goal) -> msgs.Ack:
        goal = self.progress.goal_id
        return msgs.Ack(id=tc.id, code=C.BUSY, message=f"goal {goal} is {self.state}")

    def _on_accept_goal(self, out: list[Output], now: float, tc: msgs.Goal) -> msgs.Ack:
        a = self.arm
        if a.pending is not None:
            return msgs.Ack(
                id=tc.id, code=C.BUSY,
                message=f"the arm may still run {a.pending.id}; send the goal once it has ended",
            )  # fmt: skip
        goals = tuple(goal_from_placement(g) for g in tc.placements)
        problems = goal_problems(self.model, goals)
        if problems:
            i, field, why = problems[0]
            return msgs.Ack(
                id=tc.id, code=C.VALIDATION_ERROR, message=f"placements[{i}].{field}: {why}"
            )
        self.progress = Progress(
            goal_id=tc.id, goals=[msgspec.to_builtins(g) for g in tc.placements], mode=Mode.ACTIVE
        )
        if a.wait is Wait.BACKOFF:  # the old goal's retry is moot
            self._wait(Wait.NONE)
        self._replan(out, now, "new goal")
        if self.progress.mode is Mode.HOLDING:
            return msgs.Ack(id=tc.id, code=C.INFEASIBLE, message=self.progress.detail)
        self._status(out, now)
        return msgs.Ack(id=tc.id, code=C.OK, message=f"plan of {len(self.progress.plan)} steps")

    def _on_pause(self, out: list[Output], now: float, tc: msgs.Pause) -> msgs.Ack:
        if self.arm.wait is Wait.BACKOFF:
            self._wait(Wait.NONE)
        self._set_mode(out, now, Mode.PAUSED, "paused by the ground; the step in flight finishes")
        return msgs.Ack(id=tc.id, code=C.OK)

    def _on_resume(self, out: list[Output], now: float, tc: msgs.Resume) -> msgs.Ack:
        self._set_mode(out, now, Mode.ACTIVE, "resumed")
        return msgs.Ack(id=tc.id, code=C.OK)

    def _on_abort(self, out: list[Output], now: float, tc: msgs.Abort) -> msgs.Ack:
        """Nothing more is dispatched; a step in flight is stopped; once the arm is still it
        is read, and an event says what it holds."""
        p, a = self.progress, self.arm
        p.report = True
        self._event(out, now, EK.GOAL_ABORTED, f"goal {p.goal_id} aborted")
        pending = a.pending
        if pending is None:
            if a.wait is Wait.BACKOFF:
                self._wait(Wait.NONE)
            self._set_mode(out, now, Mode.ABORTED, "aborted by the ground")
            return msgs.Ack(id=tc.id, code=C.OK, message=f"goal {p.goal_id} aborted")
        self._set_mode(out, now, Mode.ABORTED, f"aborted by the ground; stopping {pending.id}")
        if a.wait in (Wait.COMMAND, Wait.NONE):
            self._send_stop(out, now)
        return msgs.Ack(
            id=tc.id, code=C.OK, message=f"goal {p.goal_id} aborted; stopping {pending.id}"
        )
