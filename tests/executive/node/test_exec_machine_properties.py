"""Stateful property tests of the executive's state machine (docs/executive.md#invariants).

Hypothesis drives the decision core (through the node's own `Decider`, with a state file)
with random interleavings of telecommands (fresh and resent ids), the arm's replies and
feedback (delivered late, twice, never, or for unknown ids), state replies and errors, link
ups and downs, ticks and restarts from the state file. A small arm model plays by the
contract (one command at a time, REPLAYED for a known id, BUSY while running, a stop halts
without applying the step). After every step the invariants are checked:

- at most one command in flight: a new command id goes out only when every earlier one has
  a known outcome or was explicitly given up (and is then watched for as a stray);
- after an abort nothing is dispatched until a new goal is accepted;
- every dispatched step has a deadline, and the executive is never stuck: with a command
  in flight or an active goal and the arm present, something is due at a finite time;
- a command id never means two steps;
- telemetry `seq` strictly increases, across restarts;
- without restarts, replaying the recorded inputs into a fresh core gives the same outputs.

CI runs `CI_EXAMPLES` examples of up to `CI_STEPS` steps; `make soak` runs the larger setting.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import msgspec
import pytest
from core_driver import Driver, goal_of
from fake_kinematics import FakeKinematics
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from oos import msgs
from oos.data import SCENARIOS
from oos.executive.domain.operators import Operators
from oos.executive.domain.steps import apply_step
from oos.executive.htn import Success
from oos.executive.node.core import Dispatch, ExecutiveCore, Output, Publish, QueryArmState, StopArm
from oos.executive.node.inputs import Input, feed
from oos.executive.node.machine import Mode
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import state_from_snapshot, world_snapshot

CI_EXAMPLES, CI_STEPS = 100, 50
SOAK_EXAMPLES, SOAK_STEPS = 2000, 100
SCENARIO = "stack-10-move-1.yaml"
FAST_DIR = "/dev/shm" if Path("/dev/shm").is_dir() else None
"""State files in memory when possible: a synchronous=FULL commit on disk costs an fsync."""
C = msgs.ReplyCode
F = msgs.FeedbackStatus


class ExecutiveMachine(RuleBasedStateMachine):
    """The executive and a contract-abiding arm, with the network in between."""

    def __init__(self) -> None:
        super().__init__()
        self.tmp = Path(tempfile.mkdtemp(prefix="oos-machine-", dir=FAST_DIR))
        self.d = Driver(scenario=SCENARIO, store_path=self.tmp / "exec.sqlite")
        self.ops = Operators(FakeKinematics())
        self.inputs: list[Input] = []
        self.restarts = 0
        self.seen = 0  # outputs looked at so far
        # the arm (the driver's truth is its world)
        self.running: str | None = None
        self.known: dict[str, msgs.ArmFeedback] = {}
        self.steps: dict[str, msgs.Step] = {}
        # the network: what was sent and not yet delivered
        self.commands: list[msgs.ArmCommand] = []
        self.queries: list[str | None] = []
        self.stops: list[msgs.ArmStop] = []
        self.feedback: list[msgs.ArmFeedback] = []
        self.replies: list[tuple[str, msgs.Ack]] = []
        # what the executive was told
        self.settled: set[str] = set()
        self.ids: dict[str, bytes] = {}
        self.order: list[str] = []
        self.last_seq = 0
        self.aborted = False
        self.arm_up = self.ground_up = False
        self.tc_n = 0
        self.used: list[msgs.Telecommand] = []
        self._feed("start", b"{}")
        self.arm_link(True, 0.1)
        self.ground(True)
        self.telecommand("goal", again=False)

    def teardown(self) -> None:
        if self.restarts == 0:
            self._check_replay()
        self.d.close()
        shutil.rmtree(self.tmp, ignore_errors=True)

    # -- feeding, and watching what comes out ----------------------------------------------
    def _feed(self, kind: str, payload: bytes, dt: float = 0.0) -> list[Output]:
        self.d.t += dt
        self.inputs.append(Input(kind, self.d.t, payload))
        out = self.d.feed(kind, payload)
        self._watch(out)
        return out

    def _watch(self, out: list[Output]) -> None:
        for o in out:
            if isinstance(o, Publish):
                assert o.message.seq is not None and o.message.seq > self.last_seq, "seq"
                self.last_seq = o.message.seq
            elif isinstance(o, Dispatch):
                self._dispatched(o.command)
            elif isinstance(o, StopArm):
                self.stops.append(o.stop)
            elif isinstance(o, QueryArmState):
                self.queries.append(o.request.id)

    def _dispatched(self, cmd: msgs.ArmCommand) -> None:
        assert not self.aborted, f"{cmd.id} dispatched after an abort, before a new goal"
        step = msgspec.json.encode(cmd.step)
        assert self.ids.setdefault(cmd.id, step) == step, f"{cmd.id} means two steps"
        if cmd.id not in self.order:
            core = self.d.core
            given_up = set(core.arm.recent) | {core.arm.stray}
            open_ = [c for c in self.order if c not in self.settled and c not in given_up]
            assert not open_, f"{cmd.id} sent while {open_} may still run"
            self.order.append(cmd.id)
        self.commands.append(cmd)

    def _tell(self, cid: str, ack: msgs.Ack) -> None:
        body = {"command": cid, "ack": json.loads(msgs.encode(ack))}
        if ack.code not in (C.OK, C.REPLAYED) or (ack.feedback and ack.feedback.terminal):
            self.settled.add(cid)
        self._feed("ack", json.dumps(body).encode())

    # -- the ground ------------------------------------------------------------------------
    @rule(kind=st.sampled_from(["goal", "pause", "resume", "abort"]), again=st.booleans())
    def telecommand(self, kind: str, again: bool) -> None:
        if again and self.used:
            tc = self.used[-1]
        else:
            self.tc_n += 1
            tid = f"{kind[0]}{self.tc_n}"
            tc = goal_of(SCENARIO, tid) if kind == "goal" else getattr(msgs, kind.title())(id=tid)
            self.used.append(tc)
        before, aborted = len(self.d.acks), self.aborted
        if isinstance(tc, msgs.Goal):  # its own first command may go out with its answer
            self.aborted = False
        out = self._feed("tc", msgs.encode(tc))
        ack = self.d.acks[before]
        if ack.code == C.OK and isinstance(tc, msgs.Abort):
            self.aborted = True
        elif isinstance(tc, msgs.Goal) and ack.code != C.OK:
            self.aborted = aborted
            assert not (aborted and any(isinstance(o, Dispatch) for o in out)), "after abort"

    @rule(up=st.booleans())
    def ground(self, up: bool) -> None:
        self.ground_up = up
        self._feed("alive", json.dumps({"node": "ground", "up": up}).encode())

    # -- the arm ---------------------------------------------------------------------------
    @rule(up=st.sampled_from([True, True, False]), dt=st.sampled_from([0.1, 0.5, 2.0]))
    def arm_link(self, up: bool, dt: float) -> None:
        self.arm_up = up
        self._feed("alive", json.dumps({"node": "arm-worker", "up": up}).encode(), dt)

    @precondition(lambda self: self.commands)
    @rule(data=st.data(), lose=st.booleans(), refuse=st.sampled_from([None, None, "TIMEOUT"]))
    def deliver_command(self, data: st.DataObject, lose: bool, refuse: str | None) -> None:
        self.deliver_command_at(data.draw(st.integers(0, len(self.commands) - 1)), lose, refuse)

    def deliver_command_at(self, i: int, lose: bool, refuse: str | None) -> None:
        cmd = self.commands.pop(i)
        if cmd.id in self.known:
            ack = msgs.Ack(id=cmd.id, code=C.REPLAYED, feedback=self.known[cmd.id])
        elif self.running is not None:
            ack = msgs.Ack(id=cmd.id, code=C.BUSY, message=f"executing {self.running}")
        elif refuse is not None or not self._feasible(cmd.step):
            ack = msgs.Ack(id=cmd.id, code=C(refuse or "INFEASIBLE"), message="refused")
        else:
            self.running = cmd.id
            self.steps[cmd.id] = cmd.step
            self.known[cmd.id] = self._fb(cmd.id, F.RUNNING)
            ack = msgs.Ack(id=cmd.id, code=C.OK)
        if not lose:
            self.replies.append((cmd.id, ack))

    @precondition(lambda self: self.running is not None)
    @rule(ok=st.booleans())
    def finish(self, ok: bool) -> None:
        cid = self.running
        assert cid is not None
        step = self.steps[cid]
        if ok and isinstance(apply_step(self.ops, self.d.truth, step), Success):
            fb = self._fb(cid, F.SUCCEEDED)
        else:
            fb = self._fb(cid, F.FAILED, C.EXECUTION_ERROR, "injected")
        self.running = None
        self.known[cid] = fb
        self.feedback.append(fb)

    @rule(rounds=st.integers(1, 6))
    def serve(self, rounds: int) -> None:
        """The arm and the network doing their job: everything delivered, in order, the
        running step succeeding (what moves a goal forward between the faults)."""
        for _ in range(rounds):
            while self.stops:
                self.deliver_stop()
            while self.commands:
                self.deliver_command_at(0, lose=False, refuse=None)
            while self.replies:
                self._tell(*self.replies.pop(0))
            if self.running is not None:
                self.finish(ok=True)
            while self.feedback:
                fb = self.feedback.pop(0)
                self.settled.add(fb.id)
                self._feed("feedback", msgs.encode(fb))
            while self.queries:
                self.deliver_query(error=False, lose=False)
            self._feed("tick", b"{}", 0.5)

    @precondition(lambda self: self.stops)
    @rule()
    def deliver_stop(self) -> None:
        stop = self.stops.pop(0)
        if self.running is not None and self.running == stop.command:
            fb = self._fb(self.running, F.FAILED, C.EXECUTION_ERROR, "stopped")
            self.known[self.running] = fb
            self.feedback.append(fb)
            self.running = None
        self.replies.append((stop.id, msgs.Ack(id=stop.id, code=C.OK)))

    @precondition(lambda self: self.replies)
    @rule(data=st.data(), twice=st.booleans())
    def deliver_reply(self, data: st.DataObject, twice: bool) -> None:
        i = data.draw(st.integers(0, len(self.replies) - 1))
        cid, ack = self.replies[i] if twice else self.replies.pop(i)
        self._tell(cid, ack)

    @precondition(lambda self: self.feedback)
    @rule(data=st.data(), twice=st.booleans(), lose=st.booleans())
    def deliver_feedback(self, data: st.DataObject, twice: bool, lose: bool) -> None:
        i = data.draw(st.integers(0, len(self.feedback) - 1))
        fb = self.feedback[i] if twice else self.feedback.pop(i)
        if lose:
            return
        if fb.terminal:
            self.settled.add(fb.id)
        self._feed("feedback", msgs.encode(fb))

    @rule(terminal=st.booleans())
    def unknown_feedback(self, terminal: bool) -> None:
        status = F.SUCCEEDED if terminal else F.RUNNING
        self._feed("feedback", msgs.encode(self._fb("nobody/7", status)))

    @precondition(lambda self: self.order)
    @rule()
    def late_busy(self) -> None:
        cid = self.order[0]
        ack = msgs.Ack(id=cid, code=C.BUSY, message="late")
        self._feed(
            "ack", json.dumps({"command": cid, "ack": json.loads(msgs.encode(ack))}).encode()
        )

    @precondition(lambda self: self.queries)
    @rule(error=st.booleans(), lose=st.booleans())
    def deliver_query(self, error: bool, lose: bool) -> None:
        rid = self.queries.pop(0)
        if lose:
            return
        if error:
            ack = msgs.Ack(id=rid, code=C.FORMAT_ERROR, message="cannot read")
            self._feed("state_error", msgs.encode(ack))
            return
        snap = world_snapshot(self.d.truth)
        reply = msgs.StateReply(
            id=rid, time=self.d.t, busy=self.running, arm=msgs.ArmState(grasped=snap.grasped),
            world=snap,
        )  # fmt: skip
        self._feed("state", msgs.encode(reply))

    # -- time and restarts -----------------------------------------------------------------
    @rule(dt=st.sampled_from([0.05, 0.6, 1.5, 4.0, 12.0, 45.0]))
    def tick(self, dt: float) -> None:
        self._feed("tick", b"{}", dt)

    @rule()
    def tick_when_due(self) -> None:
        due = self.d.core.wake_at()
        if due != float("inf"):
            self._feed("tick", b"{}", max(0.0, due - self.d.t))

    @rule()
    def restart(self) -> None:
        self.restarts += 1
        self.d.close()
        self.d._open()
        self.queries.clear()  # queries and their replies belonged to the old process
        self.replies.clear()
        self._feed("start", b"{}")
        for node, up in (("arm-worker", self.arm_up), ("ground", self.ground_up)):
            if up:  # the liveliness history
                self._feed("alive", json.dumps({"node": node, "up": True}).encode())

    # -- invariants ------------------------------------------------------------------------
    @invariant()
    def never_stuck(self) -> None:
        core = self.d.core
        a = core.arm
        busy = core.mode is Mode.ACTIVE or a.pending is not None or core.progress.report
        if busy and core.arm_present:
            due = [t for t in (core._timer(), core._loss_due()) if t is not None]
            assert due, f"stuck: {core.mode} {a.wait} pending={a.pending}"
        if a.pending is not None:
            assert a.pending.deadline < float("inf")

    # -- helpers ---------------------------------------------------------------------------
    def _fb(
        self, cid: str, status: msgs.FeedbackStatus, code: msgs.ReplyCode = C.OK, text: str = ""
    ) -> msgs.ArmFeedback:
        grasped = world_snapshot(self.d.truth).grasped
        return msgs.ArmFeedback(
            id=cid, time=self.d.t, status=status, code=code, message=text,
            arm=msgs.ArmState(grasped=grasped),
        )  # fmt: skip

    def _feasible(self, step: msgs.Step) -> bool:
        scratch = state_from_snapshot(self.d.truth, world_snapshot(self.d.truth))
        return isinstance(apply_step(self.ops, scratch, step), Success)

    def _check_replay(self) -> None:
        """The recorded inputs, fed to a fresh core, give the same outputs."""
        core = ExecutiveCore(
            load_scenario(SCENARIOS / SCENARIO).state, FakeKinematics(), "test", 30.0
        )
        replayed: list[Output] = []
        for item in self.inputs:
            replayed += feed(core, item)[0]
        assert [_norm(o) for o in replayed] == [_norm(o) for o in self.d.outputs]


def _norm(o: Output) -> bytes:
    if isinstance(o, Publish) and isinstance(o.message, msgs.Plan):
        stats = msgspec.structs.replace(o.message.planner, time_ms=0.0)
        return msgs.encode(msgspec.structs.replace(o.message, planner=stats))
    if isinstance(o, Publish):
        return msgs.encode(o.message)
    return repr(o).encode()


_ci = settings(
    max_examples=CI_EXAMPLES, stateful_step_count=CI_STEPS, deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)  # fmt: skip
TestExecutiveMachine = ExecutiveMachine.TestCase
TestExecutiveMachine.settings = _ci


@pytest.mark.soak
def test_the_state_machine_at_soak_size() -> None:
    """`make soak`: the same machine with many more, longer examples."""
    big = settings(_ci, max_examples=SOAK_EXAMPLES, stateful_step_count=SOAK_STEPS)
    from hypothesis.stateful import run_state_machine_as_test

    run_state_machine_as_test(ExecutiveMachine, settings=big)
