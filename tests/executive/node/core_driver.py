"""A driver for the executive's decisions without Zenoh: inputs go in as the node feeds
them (`inputs.feed` through the node's own per-input step when there is one), and a scripted
arm answers with acks, feedback and state replies on its own ground truth.

The fault tests and the stateful property tests use it. It reads what the core decided only
from its outputs (commands, state queries, stops, telemetry), as the arm and the ground would.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
from fake_kinematics import FakeKinematics  # tests/executive, on the path (its conftest)

from oos import msgs
from oos.data import SCENARIOS
from oos.executive.domain.operators import Operators
from oos.executive.domain.steps import apply_step
from oos.executive.htn import Success
from oos.executive.node import executive_node
from oos.executive.node.core import ExecutiveCore, Output, Publish
from oos.executive.node.inputs import Input, feed
from oos.executive.node.store import ExecutiveStore
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import world_snapshot
from oos.executive.world.state import WorldState

try:  # the node's Zenoh-free step (inputs -> decisions -> persistence -> outputs)
    from oos.executive.node.decider import Decider
except ImportError:  # an executive without one persists from inside its handlers
    Decider = None  # type: ignore[assignment,misc]

NS = "oos/servicer1"
ARM_NODE = msgs.ARM_NODE
STACK = "stack-10-move-3.yaml"
C = msgs.ReplyCode
OK = C.OK
RUNNING = msgs.FeedbackStatus.RUNNING


def topic(o: Output) -> str:
    return executive_node.output_record(o, NS)[0]


def is_command(o: Output) -> bool:
    return topic(o).endswith("/cmd")


def is_query(o: Output) -> bool:
    return not is_command(o) and not isinstance(o, Publish) and not topic(o).endswith("/stop")


def is_stop(o: Output) -> bool:
    return topic(o).endswith("/stop")


def commands(out: list[Output]) -> list[msgs.ArmCommand]:
    return [o.command for o in out if is_command(o)]  # type: ignore[attr-defined]


def stops(out: list[Output]) -> list[msgs.ArmStop]:
    return [
        msgs.decode(executive_node.output_record(o, NS)[1], msgs.ArmStop) for o in out if is_stop(o)
    ]


def queries(out: list[Output]) -> list[Output]:
    return [o for o in out if is_query(o)]


def published(out: list[Output], kind: type) -> list[Any]:
    return [o.message for o in out if isinstance(o, Publish) and isinstance(o.message, kind)]


def goal_of(scenario: str = STACK, goal_id: str = "g1") -> msgs.Goal:
    sc = load_scenario(SCENARIOS / scenario)
    return msgs.Goal(id=goal_id, placements=tuple(placement_message(g) for g in sc.goals))


@dataclass
class Driver:
    """One executive core (with an optional state file) and a scripted arm."""

    scenario: str = STACK
    store_path: Path | None = None
    step_timeout: float = 30.0
    t: float = 1000.0
    outputs: list[Output] = field(default_factory=list)
    acks: list[msgs.Ack] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.truth: WorldState = load_scenario(SCENARIOS / self.scenario).state
        self.ops = Operators(FakeKinematics())
        self._open()

    # -- the executive -------------------------------------------------------------------
    def _open(self) -> None:
        self.core = ExecutiveCore(
            load_scenario(SCENARIOS / self.scenario).state, FakeKinematics(), "test",
            self.step_timeout,
        )  # fmt: skip
        self.decider = None
        self.store = None
        if Decider is not None:
            self.decider = Decider(self.core, self.store_path)
        elif self.store_path is not None:
            store = ExecutiveStore(self.store_path)
            store.load(self.core)
            self.core.on_change = lambda: store.save(self.core)
            self.store = store

    def close(self) -> None:
        if self.decider is not None:
            self.decider.close()
        elif self.store is not None:
            self.store.close()

    def restart(self, order: tuple[str, ...] = ("start", "alive")) -> list[Output]:
        """A killed executive started again on the same state file; `order` says whether the
        start input or the arm's liveliness (history) comes first."""
        self.close()
        self._open()
        out: list[Output] = []
        for what in order:
            out += self.feed("start", b"{}") if what == "start" else self.arm(True)
        return out

    def feed(self, kind: str, payload: bytes, dt: float = 0.0) -> list[Output]:
        self.t += dt
        item = Input(kind, self.t, payload)
        if self.decider is not None and kind == "start":  # it says what it found on disk
            out, ack = self.decider.start(self.t), None
        elif self.decider is not None:
            out, ack = self.decider.handle(item)
        else:
            out, ack = feed(self.core, item)
        if ack is not None:
            self.acks.append(ack)
        self.outputs += out
        return out

    # -- inputs --------------------------------------------------------------------------
    def tc(self, tc: msgs.Telecommand | bytes, dt: float = 0.0) -> msgs.Ack:
        n = len(self.acks)
        self.feed("tc", tc if isinstance(tc, bytes) else msgs.encode(tc), dt)
        assert len(self.acks) == n + 1, "the telecommand got no reply"
        return self.acks[-1]

    def alive(self, node: str, up: bool, dt: float = 0.0) -> list[Output]:
        return self.feed("alive", json.dumps({"node": node, "up": up}).encode(), dt)

    def arm(self, up: bool, dt: float = 0.0) -> list[Output]:
        return self.alive(ARM_NODE, up, dt)

    def tick(self, dt: float = 0.0) -> list[Output]:
        return self.feed("tick", b"{}", dt)

    def ack(
        self, cid: str, code: msgs.ReplyCode = OK, message: str = "", dt: float = 0.0,
        feedback: msgs.ArmFeedback | None = None,
    ) -> list[Output]:  # fmt: skip
        a = msgs.Ack(id=cid, code=code, message=message, feedback=feedback)
        body = {"command": cid, "ack": json.loads(msgs.encode(a))}
        return self.feed("ack", json.dumps(body).encode(), dt)

    def fb(
        self, cid: str, status: msgs.FeedbackStatus, code: msgs.ReplyCode = OK,
        message: str = "", fault: msgs.Fault | None = None, dt: float = 0.0,
    ) -> msgs.ArmFeedback:  # fmt: skip
        if status == msgs.FeedbackStatus.FAILED and code == OK:
            code = msgs.ReplyCode.EXECUTION_ERROR
        grasped = world_snapshot(self.truth).grasped
        return msgs.ArmFeedback(
            id=cid, time=self.t + dt, status=status, code=code, message=message,
            arm=msgs.ArmState(grasped=grasped), fault=fault,
        )  # fmt: skip

    def feedback(self, fb: msgs.ArmFeedback, dt: float = 0.0) -> list[Output]:
        return self.feed("feedback", msgs.encode(fb), dt)

    def succeed(self, cmd: msgs.ArmCommand, dt: float = 0.0) -> list[Output]:
        """The arm runs `cmd` on its ground truth and reports success."""
        assert isinstance(apply_step(self.ops, self.truth, cmd.step), Success), cmd
        return self.feedback(self.fb(cmd.id, msgs.FeedbackStatus.SUCCEEDED), dt)

    def fail(self, cid: str, message: str = "injected", dt: float = 0.0) -> list[Output]:
        return self.feedback(self.fb(cid, msgs.FeedbackStatus.FAILED, message=message), dt)

    def state_reply(
        self, busy: str | None = None, world: msgs.WorldSnapshot | None = None, dt: float = 0.0
    ) -> list[Output]:
        """The arm's ground truth, echoing the id of the last state query if it had one."""
        snap = world or world_snapshot(self.truth)
        rid = self.last_query_id()
        reply = msgs.StateReply(
            id=rid, time=self.t + dt, busy=busy, arm=msgs.ArmState(grasped=snap.grasped),
            world=snap,
        )  # fmt: skip
        return self.feed("state", msgs.encode(reply), dt)

    # -- what came out -------------------------------------------------------------------
    def last_query_id(self) -> str | None:
        for o in reversed(self.outputs):
            if is_query(o):
                request = getattr(o, "request", None)
                return None if request is None else request.id  # type: ignore[no-any-return]
        return None

    def statuses(self) -> list[msgs.Status]:
        return published(self.outputs, msgs.Status)

    def events(self) -> list[msgs.Event]:
        return published(self.outputs, msgs.Event)

    def state(self) -> str:
        return str(self.statuses()[-1].state)

    def commands(self) -> list[msgs.ArmCommand]:
        return commands(self.outputs)

    def seqs(self) -> list[int]:
        return [o.message.seq for o in self.outputs if isinstance(o, Publish)]


def started(d: Driver) -> msgs.ArmCommand:
    """Arm up, the stack goal accepted: its first command (not yet answered)."""
    d.arm(True)
    assert d.tc(goal_of()).code == OK
    return d.commands()[-1]


def one_step_per_id(cmds: list[msgs.ArmCommand]) -> bool:
    """No command id was ever sent with two different steps."""
    steps: dict[str, set[bytes]] = {}
    for c in cmds:
        steps.setdefault(c.id, set()).add(msgspec.json.encode(c.step))
    return all(len(s) == 1 for s in steps.values())


def answer_queries(d: Driver, out: list[Output], busy: str | None = None) -> list[Output]:
    """Answers every state query in `out` (and in what the answers lead to) from the truth."""
    done: list[Output] = []
    todo = list(out)
    while todo:
        o = todo.pop(0)
        if o in queries([o]):
            more = d.state_reply(busy=busy)
            done += more
            todo += more
    return done
