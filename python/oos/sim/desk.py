"""The command desk: decides the reply to every arm command and stop, and runs accepted ones.

Kept apart from Zenoh so that the rules of the contract (msgs README: idempotency,
deadlines, BUSY, stop) read in one place and can be driven without a session. The order of
the checks is the contract's: an unreadable payload gets FORMAT_ERROR/VALIDATION_ERROR, a
known id REPLAYED (even while it runs, so a resend after a lost reply learns where it is),
then BUSY, TIMEOUT, INFEASIBLE; only then is the command accepted and counted for the fault
script. Only accepted ids are remembered: a refused command never ran, so its id may be
sent again.

Execution runs in one worker thread per command (the arm does one at a time), never in a
Zenoh handler; the terminal feedback is recorded, `busy` cleared and the node told (report,
saved state) *before* it is published, so an executive reacting at once to `succeeded` is
not told BUSY, and a crash right after the publication cannot forget the step.

A stop halts the running command at the end of its current motion segment (a standstill)
without applying its step; whether a command is stopped or ends by itself is decided in
one place under the lock, so a stop that comes too late says so and changes nothing.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, TypeVar

from oos import msgs
from oos.msgs import ArmFeedback, FeedbackStatus, ReplyCode
from oos.msgs.plan import describe_step
from oos.sim.faults import FaultPlan
from oos.sim.oracle.wire import op_name, step_dict
from oos.sim.truth import GroundTruth, Outcome

log = logging.getLogger("oos.sim.arm")
M = TypeVar("M", bound=msgs.Message)

DURATIONS = {"position_servicer": 2.0, "pick": 1.5, "place": 1.5, "lock": 0.5, "unlock": 0.5}
"""Simulated seconds per operator at speed 1 (divided by `--speed`; speed 0 = instant)."""
TICK = 0.25
"""Seconds between `running` feedbacks while a step runs: one motion segment."""
STOPPED = "stopped"
"""The message of the terminal feedback of a stopped command (msgs README, `stop`)."""


class After(Enum):
    """What the node must do once the reply to a command has gone out."""

    NOTHING = "nothing"
    RUN = "run"
    DROP_LINK = "drop_link"
    CRASH = "crash"


@dataclass(frozen=True)
class Decision:
    """The reply to send (after `delay` s), and what follows it (`command` set when accepted)."""

    ack: msgs.Ack
    after: After = After.NOTHING
    command: msgs.ArmCommand | None = None
    number: int = 0
    delay: float = 0.0


@dataclass
class _Run:
    """The command the arm executes now."""

    cmd: msgs.ArmCommand
    number: int
    halt: threading.Event = field(default_factory=threading.Event)
    ending: bool = False
    """Its outcome is being decided: too late to stop it."""


class CommandDesk:
    """Replies to commands and stops, and executes accepted commands on the ground truth."""

    def __init__(
        self,
        truth: GroundTruth,
        faults: FaultPlan,
        speed: float,
        publish: Callable[[ArmFeedback], None],
        on_change: Callable[[], None] = lambda: None,
    ) -> None:
        self.truth = truth
        self.faults = faults
        self.speed = speed
        self.publish = publish
        self.on_change = on_change
        self.accepted = 0
        self.latest: dict[str, ArmFeedback] = {}
        self.commands: list[dict[str, Any]] = []
        """Every accepted command in order: number, id, step, and how it ended."""
        self.late_busy: list[str] = []
        """Ids answered with an injected late BUSY."""
        self._stops: dict[str, msgs.Ack] = {}
        self._run: _Run | None = None
        self._lock = threading.Lock()
        self._worker: threading.Thread | None = None

    def clock(self) -> float:
        """The arm's clock: seconds since the epoch, plus the injected skew."""
        return time.time() + self.faults.clock_skew

    @property
    def busy(self) -> str | None:
        """Id of the command running now, or None."""
        run = self._run
        return run.cmd.id if run is not None else None

    def decide(self, data: bytes) -> Decision:
        """The reply to one command payload; reserves the arm when it accepts."""
        cmd = read(data, msgs.ArmCommand)
        if isinstance(cmd, msgs.Ack):
            return Decision(cmd)
        with self._lock:
            if cmd.id in self.latest:
                fb = self.latest[cmd.id]
                return Decision(_ack(cmd, ReplyCode.REPLAYED, f"already {fb.status}", fb))
            if self._run is not None:
                return Decision(_ack(cmd, ReplyCode.BUSY, f"executing {self._run.cmd.id}"))
            if self.clock() > cmd.deadline:
                return Decision(_ack(cmd, ReplyCode.TIMEOUT, "arrived after its deadline"))
            reason = self.truth.check(cmd.step)
            if reason is not None:
                return Decision(_ack(cmd, ReplyCode.INFEASIBLE, reason))
            n = self.accepted + 1
            late = self.faults.late_busy.pop(n, None)
            if late is None:
                self.accepted = n
                self._run = _Run(cmd, n)
                self.latest[cmd.id] = self._feedback(cmd.id, FeedbackStatus.RUNNING)
                self.commands.append(
                    {"n": n, "id": cmd.id, "step": step_dict(cmd.step), "status": "running"}
                    | {"t": time.time()}  # true time (not the skewed arm clock), for audits
                )
            else:
                self.late_busy.append(cmd.id)
        if late is not None:
            log.info("late BUSY for %s in %.2f s (injected)", cmd.id, late)
            self.on_change()
            ack = _ack(cmd, ReplyCode.BUSY, "executing another command (injected late BUSY)")
            return Decision(ack, delay=late)
        after = After.RUN
        if n == self.faults.crash_at:
            after = After.CRASH
        elif n in self.faults.link_drops:
            after = After.DROP_LINK
        log.info("accepted #%d %s: %s", n, cmd.id, describe_step(cmd.step))
        self.on_change()  # saved before the Ack: a restart knows #n was taken
        return Decision(_ack(cmd, ReplyCode.OK, "accepted"), after, cmd, n)

    def stop(self, data: bytes) -> msgs.Ack:
        """The reply to one `ArmStop` payload; asks the running command to halt if it is
        the one named (or any, when none is). Never raises on bad input."""
        req = read(data, msgs.ArmStop)
        if isinstance(req, msgs.Ack):
            return req
        with self._lock:
            first = self._stops.get(req.id)
            if first is not None:
                return msgs.Ack(
                    id=req.id, code=ReplyCode.REPLAYED, message=f"already answered: {first.message}"
                )
            run = self._run
            if run is None:
                text = "nothing runs: nothing to stop"
                if req.command is not None and req.command in self.latest:
                    text = f"{req.command} already {self.latest[req.command].status}"
            elif req.command is not None and req.command != run.cmd.id:
                text = f"{req.command} is not running ({run.cmd.id} is): nothing stopped"
            elif run.ending:
                text = f"{run.cmd.id} is ending: too late to stop it"
            else:
                run.halt.set()
                text = f"stopping {run.cmd.id} at the next standstill"
            ack = msgs.Ack(id=req.id, code=ReplyCode.OK, message=text)
            self._stops[req.id] = ack
        log.info("stop %s: %s", req.id, text)
        return ack

    def start(self, decision: Decision) -> None:
        """Runs an accepted command in the worker thread (call after the reply is sent)."""
        run = self._run
        assert decision.command is not None and run is not None
        assert run.cmd.id == decision.command.id
        self._worker = threading.Thread(
            target=self._run_safely, args=(run,), name=f"exec-{decision.number}", daemon=True
        )
        self._worker.start()

    def wait_idle(self, timeout: float) -> None:
        """Let a running command finish (at exit), up to `timeout` s."""
        if self._worker is not None:
            self._worker.join(timeout)

    def memory(self) -> dict[str, Any]:
        """What the desk must remember across a restart of the node (see `recall`)."""
        with self._lock:
            ended = {k: f for k, f in self.latest.items() if f.terminal}
            return {
                "accepted": self.accepted,
                "ended": {k: msgs.encode(f).decode() for k, f in ended.items()},
                "commands": [dict(c) for c in self.commands],
                "late_busy": list(self.late_busy),
            }

    def recall(self, saved: dict[str, Any]) -> None:
        """Take back `memory()` of an earlier run: ended ids stay REPLAYED, counts go on.
        A command that ran when the node died never finished: it is forgotten."""
        with self._lock:
            self.accepted = int(saved["accepted"])
            self.latest = {
                k: msgs.decode(v.encode(), ArmFeedback) for k, v in saved["ended"].items()
            }
            self.commands = [
                c if c["id"] in self.latest else c | {"status": "lost: the arm node restarted"}
                for c in saved["commands"]
            ]
            self.late_busy = list(saved["late_busy"])
            for n in list(self.faults.late_busy):
                if n <= self.accepted:
                    del self.faults.late_busy[n]

    def _run_safely(self, run: _Run) -> None:
        try:
            self._execute(run)
        except Exception as e:  # a stub bug must not leave the arm busy forever
            log.exception("command %s crashed the stub", run.cmd.id)
            outcome = Outcome(ReplyCode.EXECUTION_ERROR, f"arm stub error: {e!r}")
            self._emit(run.cmd.id, FeedbackStatus.FAILED, outcome, terminal=True)

    def _execute(self, run: _Run) -> None:
        cmd, n = run.cmd, run.number
        duration = DURATIONS[op_name(cmd.step)] / self.speed if self.speed > 0 else 0.0
        start = self.truth.arm_state().joints
        target = tuple(getattr(cmd.step, "joints", ())) or start
        self._emit(cmd.id, FeedbackStatus.RUNNING, joints=start)
        t0 = self.clock()
        late = t0 + duration > cmd.deadline
        run_for = max(0.0, min(duration, cmd.deadline - t0)) if late else duration
        ticks = max(1, round(run_for / TICK))
        share = run_for / duration if duration else 1.0
        done = 0
        for i in range(1, ticks + 1):
            if run.halt.is_set():
                break
            time.sleep(run_for / ticks)  # a segment is always finished: it ends at rest
            done = i
            if i < ticks:
                frac = i / ticks * share
                self._emit(
                    cmd.id, FeedbackStatus.RUNNING, progress=frac, joints=_mix(start, target, frac)
                )
        with self._lock:
            stopped = run.halt.is_set()
            run.ending = True
        if stopped:
            outcome = Outcome(ReplyCode.EXECUTION_ERROR, STOPPED)
        elif late:
            outcome = Outcome(
                ReplyCode.TIMEOUT, f"cannot finish {duration:.2f} s of work by the deadline"
            )
        elif n in self.faults.fail:
            outcome = Outcome(self.faults.fail[n], f"injected failure of command #{n}")
        else:
            outcome = self.truth.execute(cmd.id, cmd.step)
        progress = 1.0 if outcome.ok else done / ticks * share
        status = FeedbackStatus.SUCCEEDED if outcome.ok else FeedbackStatus.FAILED
        log.info("%s #%d %s: %s %s", status, n, cmd.id, outcome.code, outcome.message)
        self._emit(cmd.id, status, outcome, progress, terminal=True)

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
                self._run = None
                applied = outcome is not None and outcome.ok
                for entry in reversed(self.commands):  # the latest run of that id
                    if entry["id"] == cid:
                        entry |= {"status": str(status), "code": str(fb.code)}
                        entry |= {"message": fb.message, "applied": applied}
                        entry["t_end"] = time.time()
                        break
        if terminal:
            self.on_change()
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
            time=max(0.0, self.clock()),
            status=status,
            code=outcome.code if outcome else ReplyCode.OK,
            message=outcome.message if outcome else "",
            progress=min(1.0, max(0.0, progress)),
            arm=arm,
            fault=outcome.fault if outcome else None,
        )


def read(data: bytes, type_: type[M]) -> M | msgs.Ack:
    """`data` decoded as `type_`, or the Ack that refuses it. Whatever the bytes, this
    returns: a payload that breaks the decoder itself (nesting too deep for it) is a
    FORMAT_ERROR too, never an exception in a handler thread."""
    try:
        return msgs.decode(data, type_)
    except msgs.DecodeError as e:
        return msgs.Ack(id=e.id, code=e.code, message=str(e))
    except (RecursionError, ValueError, TypeError, UnicodeError) as e:
        return msgs.Ack(id=None, code=ReplyCode.FORMAT_ERROR, message=f"unreadable: {e}")


def _ack(
    cmd: msgs.ArmCommand, code: ReplyCode, message: str, fb: ArmFeedback | None = None
) -> msgs.Ack:
    return msgs.Ack(id=cmd.id, code=code, message=message, feedback=fb)


def _mix(a: tuple[float, ...], b: tuple[float, ...], frac: float) -> tuple[float, ...]:
    """Joints a fraction of the way from `a` to `b` (b alone when the lengths differ)."""
    if len(a) != len(b):
        return b if frac >= 0.5 else a
    return tuple(x + (y - x) * frac for x, y in zip(a, b, strict=True))
