"""One realistic example of every message (and of every kind, op and fault inside them).

Tests round-trip and schema-check these, the README shows them, and other packages'
tests may use them as fixtures, so the examples cannot drift from the structs: they *are*
structs. The scene is docs/domain.md#files's: M1 moves from beside the anchor M0 to its other
side, using the worker arm.
"""

from __future__ import annotations

from oos.msgs import (
    ARM_NODE,
    GROUND_NODE,
    Abort,
    Ack,
    ArmCommand,
    ArmFeedback,
    ArmState,
    ArmStop,
    Auth,
    Event,
    EventKind,
    ExecState,
    FeedbackStatus,
    Goal,
    JammedLock,
    LinkState,
    Lock,
    Message,
    ModuleState,
    Pause,
    Pick,
    Place,
    Placement,
    Plan,
    PlannerStats,
    PositionServicer,
    Query,
    ReplyCode,
    Resume,
    ServicerPose,
    StateReply,
    StateRequest,
    Status,
    Step,
    UngraspableFace,
    Unlock,
    WorldSnapshot,
    WorldTelemetry,
)

__all__ = ["T0", "examples"]

T0 = 1_797_000_000.0
"""The examples' clock: an arbitrary UNIX time in 2026."""

_AUTH = Auth(
    spi=1,
    seq=1797000000000001,
    mac="6f61d4b1c24ec95a766f7294ec300e5ea6ca920631ad5dc13367fa3a89cab557",
)
"""A signature as it looks (the MAC is a placeholder: it is not over these messages)."""
_POSE = ServicerPose(cell=(1, -1, 0), offset=(0, 1, 0), orientation=0)
_PICK = Pick(arm="worker", module="M1", face="-y", joints=(0.1, 0.4, 0.0, 1.2, 0.0, 0.3, 0.0))
_PLACE = Place(
    arm="worker",
    module="M1",
    cell=(-1, 0, 0),
    orientation=(0, 0, 0),
    joints=(-0.2, 0.5, 0.0, 1.1, 0.0, 0.4, 0.0),
)
_STEPS: tuple[Step, ...] = (
    PositionServicer(pose=_POSE),
    _PICK,
    Unlock(a=("M1", "-x"), b=("M0", "+x")),
    _PLACE,
    Lock(a=("M1", "+x"), b=("M0", "-x")),
    Unlock(a=("worker", "tool"), b=("M1", "-y")),
)
_WORLD = WorldSnapshot(
    modules=(
        ModuleState(id="M0", cell=(0, 0, 0)),
        ModuleState(id="M1", cell=(1, 0, 0), orientation=(0, 0, 90), payload={"+z": "antenna"}),
    ),
    locks=((("M0", "+x"), ("M1", "-x")), (("worker", "tool"), ("M1", "-y"))),
    anchor="M0",
    grasped=("M1", "-y"),
    servicer=_POSE,
    faults=(UngraspableFace(face=("M1", "+y")),),
)
_ARM = ArmState(joints=_PICK.joints, grasped=("M1", "-y"))
_DONE = ArmFeedback(
    id="exec-7", time=T0 + 4.0, status=FeedbackStatus.SUCCEEDED, progress=1.0, arm=_ARM
)


def examples() -> dict[str, list[Message]]:
    """Examples by the names of `msgs.MESSAGE_TYPES`; every kind, op and fault appears."""
    return {
        "tc": [
            Goal(
                id="gs-001",
                sender="ground-1",
                placements=(Placement(module="M1", cell=(-1, 0, 0), orientation=(0, 0, 0)),),
            ),
            Pause(id="gs-002", sender="ground-1", auth=_AUTH),
            Resume(id="gs-003"),
            Abort(id="gs-004", sender="ground-1"),
        ],
        "exec_query": [
            Query(kind="status", id="gs-005", sender="ground-1", auth=_AUTH),
            Query(kind="fetch-log", id="gs-006"),
        ],
        "ack": [
            Ack(id="gs-001", code=ReplyCode.OK, message="goal accepted"),
            Ack(id=None, code=ReplyCode.FORMAT_ERROR, message="malformed JSON"),
            Ack(id="exec-7", code=ReplyCode.REPLAYED, message="already done", feedback=_DONE),
        ],
        "tm_status": [
            Status(
                seq=42,
                time=T0 + 1.5,
                state=ExecState.EXECUTING,
                goal_id="gs-001",
                step_index=1,
                step_total=len(_STEPS),
                current_step=_PICK,
                replans=0,
                links={GROUND_NODE: LinkState.UP, ARM_NODE: LinkState.UP},
            ),
            Status(seq=0, time=T0, state=ExecState.IDLE),
        ],
        "tm_plan": [
            Plan(
                scenario="stack-10-move-3",
                goal_id="gs-001",
                seq=41,
                planner=PlannerStats(time_ms=0.41, expansions=57),
                steps=_STEPS,
            ),
            Plan(scenario="empty", planner=PlannerStats(time_ms=0.01, expansions=0), steps=()),
        ],
        "tm_event": [
            Event(
                seq=43,
                time=T0 + 2.0,
                kind=EventKind.STEP_FAILED,
                message="unlock M1 -x / M0 +x: the lock did not open",
                goal_id="gs-001",
            ),
        ],
        "tm_world": [WorldTelemetry(seq=44, time=T0 + 2.1, world=_WORLD)],
        "arm_cmd": [
            ArmCommand(id=f"exec-{i}", deadline=T0 + 30.0, step=step)
            for i, step in enumerate(_STEPS)
        ],
        "arm_feedback": [
            ArmFeedback(
                id="exec-1",
                time=T0 + 1.0,
                status=FeedbackStatus.RUNNING,
                progress=0.5,
                arm=ArmState(joints=(0.05, 0.2, 0.0, 0.6, 0.0, 0.15, 0.0)),
            ),
            _DONE,
            ArmFeedback(
                id="exec-2",
                time=T0 + 3.0,
                status=FeedbackStatus.FAILED,
                code=ReplyCode.EXECUTION_ERROR,
                message="lock M1 -x / M0 +x did not open",
                progress=0.2,
                arm=_ARM,
                fault=JammedLock(a=("M1", "-x"), b=("M0", "+x")),
            ),
        ],
        "arm_stop": [ArmStop(id="exec-s1", command="exec-2"), ArmStop(id="exec-s2")],
        "arm_state_request": [StateRequest(id="exec-q1"), StateRequest()],
        "arm_state": [
            StateReply(id="exec-q1", time=T0 + 5.0, busy=None, arm=_ARM, world=_WORLD),
        ],
    }
