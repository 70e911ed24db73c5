"""`msgs`: the wire contract of oos (msgs/README.md).

Typed message structs, the reply-code table, the Zenoh key expressions and the JSON codec.
Everything a node needs is importable from here:

    from oos.msgs import ArmCommand, Pick, decode, encode, keys
    payload = encode(ArmCommand(id="c1", deadline=t + 30, step=Pick(arm="worker", ...)))

See `msgs/README.md` for the contract as a ground station or arm driver sees it.
"""

from oos.msgs import keys
from oos.msgs.ack import Ack
from oos.msgs.arm import (
    ArmCommand,
    ArmFeedback,
    ArmStop,
    FeedbackStatus,
    StateReply,
    StateRequest,
)
from oos.msgs.auth import Auth
from oos.msgs.base import Message, Part
from oos.msgs.codec import DecodeError, decode, decode_tc, encode
from oos.msgs.codes import ReplyCode
from oos.msgs.names import ARM_NODE, FACES, GRIPPER_FACE, GROUND_NODE, WORKER_ARM
from oos.msgs.plan import Lock, Pick, Place, Plan, PlannerStats, PositionServicer, Step, Unlock
from oos.msgs.tc import Abort, Goal, Pause, Placement, Query, Resume, Telecommand
from oos.msgs.tm import Event, EventKind, ExecState, LinkState, Status, WorldTelemetry
from oos.msgs.validate import FieldError
from oos.msgs.world import (
    ArmState,
    Fault,
    JammedLock,
    ModuleState,
    MotionCollision,
    ServicerPose,
    UngraspableFace,
    WorldSnapshot,
)

__all__ = [
    "ARM_NODE",
    "FACES",
    "GRIPPER_FACE",
    "GROUND_NODE",
    "MESSAGE_TYPES",
    "WORKER_ARM",
    "Abort",
    "Ack",
    "ArmCommand",
    "ArmFeedback",
    "ArmState",
    "ArmStop",
    "Auth",
    "DecodeError",
    "Event",
    "EventKind",
    "ExecState",
    "Fault",
    "FeedbackStatus",
    "FieldError",
    "Goal",
    "JammedLock",
    "LinkState",
    "Lock",
    "Message",
    "ModuleState",
    "MotionCollision",
    "Part",
    "Pause",
    "Pick",
    "Place",
    "Placement",
    "Plan",
    "PlannerStats",
    "PositionServicer",
    "Query",
    "ReplyCode",
    "Resume",
    "ServicerPose",
    "StateReply",
    "StateRequest",
    "Status",
    "Step",
    "Telecommand",
    "UngraspableFace",
    "Unlock",
    "WorldSnapshot",
    "WorldTelemetry",
    "decode",
    "decode_tc",
    "encode",
    "keys",
]

MESSAGE_TYPES: dict[str, object] = {
    "tc": Telecommand,
    "exec_query": Query,
    "ack": Ack,
    "tm_status": Status,
    "tm_plan": Plan,
    "tm_event": Event,
    "tm_world": WorldTelemetry,
    "arm_cmd": ArmCommand,
    "arm_feedback": ArmFeedback,
    "arm_stop": ArmStop,
    "arm_state_request": StateRequest,
    "arm_state": StateReply,
}
"""Every top-level payload type, by the name of its `msgs/schemas/<name>.json` file. Key
payloads are named as their `msgs.keys` function (`tm_status`); `ack` and
`arm_state_request`/`arm_state` are query replies and requests. Recorders use it as
`decode(data, MESSAGE_TYPES["tm_status"])`."""
