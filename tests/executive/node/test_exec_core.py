"""ExecutiveCore without Zenoh: a ground-truth world plays the arm, using the same rules, or
the arm stub's own ground truth (`oos.sim.truth`: the oracle's rules and the motion check)."""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np

from oos import msgs
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.operators import Operators
from oos.executive.domain.steps import apply_step
from oos.executive.htn import Success
from oos.executive.node.core import Dispatch, ExecutiveCore, Output, Publish, QueryArmState
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import differences, world_snapshot
from oos.executive.world.state import WorldState
from oos.sim import oracle
from oos.sim.faults import FaultPlan
from oos.sim.truth import GroundTruth

S = msgs.ExecState


class Arm:
    """The arm's side: executes commands on its own ground truth, with optional faults."""

    def __init__(
        self,
        truth: WorldState,
        kin: ArmKinematics,
        fail: set[int] | None = None,
        ungraspable: tuple[str, str] | None = None,
    ) -> None:
        self.truth = truth
        self.ops = Operators(kin)
        self.fail = fail or set()
        self.ungraspable = ungraspable
        self.executed: list[str] = []
        self.count = 0

    def run(self, cmd: msgs.ArmCommand, now: float) -> msgs.ArmFeedback:
        self.count += 1
        arm = msgs.ArmState()
        step = cmd.step
        if self.count in self.fail:
            return msgs.ArmFeedback(
                id=cmd.id,
                time=now,
                status=msgs.FeedbackStatus.FAILED,
                code=msgs.ReplyCode.EXECUTION_ERROR,
                message="injected",
                arm=arm,
            )
        if (
            self.ungraspable
            and isinstance(step, msgs.Pick)
            and (step.module, step.face) == self.ungraspable
        ):
            fault = msgs.UngraspableFace(face=self.ungraspable)
            return msgs.ArmFeedback(
                id=cmd.id,
                time=now,
                status=msgs.FeedbackStatus.FAILED,
                code=msgs.ReplyCode.EXECUTION_ERROR,
                message="cannot grasp",
                arm=arm,
                fault=fault,
            )
        assert isinstance(apply_step(self.ops, self.truth, step), Success), step
        self.executed.append(cmd.id)
        return msgs.ArmFeedback(id=cmd.id, time=now, status=msgs.FeedbackStatus.SUCCEEDED, arm=arm)

    def state(self, now: float, rid: str | None = None) -> msgs.StateReply:
        return msgs.StateReply(
            id=rid,
            time=now,
            arm=msgs.ArmState(grasped=world_snapshot(self.truth).grasped),
            world=world_snapshot(self.truth),
        )


class StubArm:
    """The arm stub's ground truth as the arm: every step judged by the oracle's rules and
    the stub's motion check, as `oos sim` judges it."""

    def __init__(self, truth: GroundTruth) -> None:
        self.truth = truth

    def run(self, cmd: msgs.ArmCommand, now: float) -> msgs.ArmFeedback:
        got = self.truth.execute(cmd.id, cmd.step)
        status = msgs.FeedbackStatus.SUCCEEDED if got.ok else msgs.FeedbackStatus.FAILED
        arm, _ = self.truth.snapshot()
        return msgs.ArmFeedback(id=cmd.id, time=now, status=status, code=got.code,
                                message=got.message, arm=arm, fault=got.fault)  # fmt: skip

    def state(self, now: float, rid: str | None = None) -> msgs.StateReply:
        arm, world = self.truth.snapshot()
        return msgs.StateReply(id=rid, time=now, arm=arm, world=world)


def drive(
    core: ExecutiveCore, arm: Arm | StubArm, outputs: list[Output], limit: int = 500
) -> list[Publish]:
    """Carries out outputs until none are left and nothing is due, as the node would (a tick
    whenever the core has something due); returns all telemetry."""
    published: list[Publish] = []
    queue = list(outputs)
    now = 1000.0
    while limit > 0:
        limit -= 1
        if not queue:
            due = core.wake_at()
            if due == float("inf"):
                break
            now = max(now, due)
            queue += core.on_tick(now)
            continue
        o = queue.pop(0)
        now += 1.0
        if isinstance(o, Publish):
            published.append(o)
        elif isinstance(o, Dispatch):
            queue += core.on_ack(
                o.command.id, msgs.Ack(id=o.command.id, code=msgs.ReplyCode.OK), now
            )
            queue += core.on_feedback(arm.run(o.command, now), now)
        elif isinstance(o, QueryArmState):
            queue += core.on_arm_state(arm.state(now, o.request.id), now)
    return published


def goal_of(path: Path) -> msgs.Goal:
    sc = load_scenario(path)
    from oos.executive.scenario.goals import placement_message

    placements = tuple(placement_message(g) for g in sc.goals)
    return msgs.Goal(id="g1", placements=placements)


def setup(path: Path, kin: ArmKinematics, **faults: object) -> tuple[ExecutiveCore, Arm]:
    core = ExecutiveCore(load_scenario(path).state, kin, "test")
    arm = Arm(load_scenario(path).state, kin, **faults)  # type: ignore[arg-type]
    core.on_link("arm-worker", True, 999.0)
    return core, arm


def test_goal_is_reached_and_model_matches_truth(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    core, arm = setup(scenarios / "exchange-plate-3x3.yaml", arm_kinematics)
    ack, out = core.on_telecommand(goal_of(scenarios / "exchange-plate-3x3.yaml"), 1000.0)
    assert ack.code == msgs.ReplyCode.OK
    published = drive(core, arm, out)
    assert core.state == S.DONE
    assert differences(core.model, world_snapshot(arm.truth)) == []
    seqs = [p.message.seq for p in published]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    assert len(arm.executed) == len(core.progress.plan)


def test_failed_operator_leads_to_a_replan_that_reaches_the_goal(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    core, arm = setup(scenarios / "stack-10-move-3.yaml", arm_kinematics, fail={4})
    _, out = core.on_telecommand(goal_of(scenarios / "stack-10-move-3.yaml"), 1000.0)
    published = drive(core, arm, out)
    kinds = [p.message.kind for p in published if isinstance(p.message, msgs.Event)]
    assert "step_failed" in kinds and "replan" in kinds
    assert core.state == S.DONE and core.progress.replans == 1
    assert differences(core.model, world_snapshot(arm.truth)) == []


def test_ungraspable_face_is_avoided_after_the_fault(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    path = scenarios / "stack-10-move-1.yaml"
    core, _ = setup(path, arm_kinematics)
    _, out = core.on_telecommand(goal_of(path), 1000.0)
    first_pick = next(s for s in core.progress.plan if s["op"] == "pick")
    core2, arm = setup(path, arm_kinematics, ungraspable=(first_pick["module"], first_pick["face"]))
    _, out = core2.on_telecommand(goal_of(path), 1000.0)
    drive(core2, arm, out)
    assert core2.state == S.DONE
    picks = [(s["module"], s["face"]) for s in core2.progress.plan if s["op"] == "pick"]
    assert (first_pick["module"], first_pick["face"]) not in picks


def test_jammed_lock_is_never_planned_open(arm_kinematics: ArmKinematics, scenarios: Path) -> None:
    path = scenarios / "stack-10-move-3.yaml"
    core, _ = setup(path, arm_kinematics)
    jam = msgs.JammedLock(a=("M9", "-x"), b=("M8", "+x"))
    core.faults.record(jam, core.model)
    ack, _ = core.on_telecommand(goal_of(path), 1000.0)
    # M9 hangs from its only lock, which cannot open: the goal that moves M9 has no plan.
    assert ack.code == msgs.ReplyCode.INFEASIBLE
    assert core.state == S.HOLDING_SAFE and "no plan" in core.progress.detail


def test_bad_and_busy_goals_get_codes(arm_kinematics: ArmKinematics, scenarios: Path) -> None:
    path = scenarios / "stack-10-move-3.yaml"
    core, _ = setup(path, arm_kinematics)
    bad = msgs.Goal(id="g0", placements=(msgs.Placement(module="NOPE", cell=(0, 0, 0)),))
    ack, _ = core.on_telecommand(bad, 1000.0)
    assert ack.code == msgs.ReplyCode.VALIDATION_ERROR and "NOPE" in ack.message
    ack, _ = core.on_telecommand(goal_of(path), 1000.0)
    assert ack.code == msgs.ReplyCode.OK
    ack, _ = core.on_telecommand(msgspec.structs.replace(goal_of(path), id="g2"), 1001.0)
    assert ack.code == msgs.ReplyCode.BUSY
    anchor = msgs.Goal(id="g3", placements=(msgs.Placement(module="M0", cell=(5, 5, 5)),))
    core3, _ = setup(path, arm_kinematics)
    ack, _ = core3.on_telecommand(anchor, 1000.0)
    assert ack.code == msgs.ReplyCode.VALIDATION_ERROR and "anchor" in ack.message


def test_link_loss_waits_then_reconciles_and_completes(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    path = scenarios / "stack-10-move-3.yaml"
    core, arm = setup(path, arm_kinematics)
    _, out = core.on_telecommand(goal_of(path), 1000.0)
    dispatch = next(o for o in out if isinstance(o, Dispatch))
    core.on_ack(
        dispatch.command.id, msgs.Ack(id=dispatch.command.id, code=msgs.ReplyCode.OK), 1000.5
    )
    arm.run(dispatch.command, 1001.0)  # the arm executes it, but the feedback is lost
    lost = core.on_link("arm-worker", False, 1002.0)
    assert core.state == S.EXECUTING  # not yet: a loss counts once it has lasted
    lost += core.on_tick(1002.0 + core.timing.link_debounce)
    assert core.state == S.WAITING_LINK
    assert not any(isinstance(o, Dispatch) for o in lost)
    back = core.on_link("arm-worker", True, 1010.0)
    assert any(isinstance(o, QueryArmState) for o in back)
    drive(core, arm, back)
    assert core.state == S.DONE
    assert differences(core.model, world_snapshot(arm.truth)) == []


def test_a_missed_deadline_acts_once_then_waits_for_the_read(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    path = scenarios / "stack-10-move-3.yaml"
    core, _ = setup(path, arm_kinematics)
    _, out = core.on_telecommand(goal_of(path), 1000.0)
    cid = next(o for o in out if isinstance(o, Dispatch)).command.id
    core.on_ack(cid, msgs.Ack(id=cid, code=msgs.ReplyCode.OK), 1000.1)
    assert core.arm.pending is not None
    deadline = core.arm.pending.deadline
    assert core.wake_at() == deadline  # the node ticks then, not on every loop pass
    out = core.on_tick(deadline + 0.1)  # no feedback in time: read the arm, plan kept
    assert any(isinstance(o, QueryArmState) for o in out)
    assert core.state == S.PLANNING and core.arm.pending is not None
    assert core.wake_at() == deadline + 0.1 + core.timing.read_timeout
    assert core.on_tick(deadline + 1.0) == []


def test_decisions_are_deterministic(arm_kinematics: ArmKinematics, scenarios: Path) -> None:
    def run() -> list[bytes]:
        core, arm = setup(scenarios / "stack-10-move-3.yaml", arm_kinematics, fail={3})
        _, out = core.on_telecommand(goal_of(scenarios / "stack-10-move-3.yaml"), 1000.0)
        decided = []
        for p in drive(core, arm, out):
            m = p.message
            if isinstance(m, msgs.Plan):  # the planner's own time is measured, not decided
                m = msgspec.structs.replace(
                    m, planner=msgspec.structs.replace(m.planner, time_ms=0.0, motion_ms=0.0)
                )
            decided.append(msgs.encode(m))
        return decided

    assert run() == run()


OFF_STOW = (-2.769, 1.442, 0.251, -0.471, 0.285, 0.928, -0.703)
"""A free configuration at the start pose of stack-10-move-1 whose straight way to the stow
hits module M1 with link a4 (found once by a seeded search; a planned way exists)."""


def test_the_executive_replans_around_a_motion_failure(
    arm_kinematics: ArmKinematics, scenarios: Path
) -> None:
    """The stub's arm starts off the stow; the first motion, planned from the stow, hits M1
    in the true world: the stub fails the step naming link and module, the executive replans
    from the arm's joints and reaches the goal."""
    path = scenarios / "stack-10-move-1.yaml"
    checks = oracle.ArmChecks(arm_kinematics.arm_file, arm_kinematics.model)
    t = GroundTruth(oracle.World(oracle.read_scenario(path)), checks, FaultPlan())
    assert t.motion is not None
    t.motion.joints, t.joints = np.array(OFF_STOW), OFF_STOW
    sc = load_scenario(path)
    core = ExecutiveCore(sc.state, arm_kinematics, "test")
    core.on_link("arm-worker", True, 999.0)
    ack, out = core.on_telecommand(goal_of(path), 1000.0)
    assert ack.code == msgs.ReplyCode.OK
    events = [p.message for p in drive(core, StubArm(t), out) if isinstance(p.message, msgs.Event)]
    failed = [e.message for e in events if e.kind == msgs.EventKind.STEP_FAILED]
    assert core.state == msgs.ExecState.DONE
    assert failed and "link a4 hits module M1" in failed[0]
    assert core.progress.replans >= 1 and t.violations == []
    assert all(t.world.at[g.module] == g.cell for g in sc.goals)
