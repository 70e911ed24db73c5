"""The world and the events as Foxglove messages (a 3D view of the client, a log panel).

`scene_update` turns a world snapshot into a `foxglove.SceneUpdate`: a cube per module
(grey: the anchor, orange: the grasped module, blue: the others), a red plate on each payload
face, and an arrow at the servicer base along its z axis. `FoxgloveMirror` logs those and
`foxglove.Log` events to a Foxglove context: an MCAP file's (recording) or a WebSocket
server's (`oos ground watch --foxglove`).
"""

from __future__ import annotations

import math

import foxglove
from foxglove.channels import LogChannel, SceneUpdateChannel
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    Log,
    LogLevel,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)

from oos import msgs
from oos.executive.world.geometry import payload_direction

BLUE = Color(r=0.25, g=0.45, b=0.85, a=0.85)
GREY = Color(r=0.45, g=0.45, b=0.45, a=0.9)
ORANGE = Color(r=1.0, g=0.55, b=0.1, a=0.9)
RED = Color(r=0.9, g=0.1, b=0.1, a=1.0)
IDENTITY = Quaternion(x=0, y=0, z=0, w=1)


def scene_update(world: msgs.WorldSnapshot, edge: float) -> SceneUpdate:
    """The client, its payload and the servicer as one scene (frame `client`, metres)."""
    grasped = world.grasped[0] if world.grasped else None
    entities = []
    for m in world.modules:
        c = tuple(edge * v for v in m.cell)
        colour = GREY if m.id == world.anchor else ORANGE if m.id == grasped else BLUE
        cubes = [
            CubePrimitive(
                pose=Pose(position=Vector3(x=c[0], y=c[1], z=c[2]), orientation=IDENTITY),
                size=Vector3(x=edge * 0.98, y=edge * 0.98, z=edge * 0.98),
                color=colour,
            )
        ]
        for face in m.payload:
            d = payload_direction(m.orientation, face)
            centre = [c[i] + 0.5 * edge * d[i] for i in range(3)]
            size = [edge * 0.8 if d[i] == 0 else edge * 0.04 for i in range(3)]
            cubes.append(
                CubePrimitive(
                    pose=Pose(
                        position=Vector3(x=centre[0], y=centre[1], z=centre[2]),
                        orientation=IDENTITY,
                    ),
                    size=Vector3(x=size[0], y=size[1], z=size[2]),
                    color=RED,
                )
            )
        entities.append(SceneEntity(id=m.id, frame_id="client", cubes=cubes))
    s = world.servicer
    base = [edge * (s.cell[i] + 0.5 * s.offset[i]) for i in range(3)]
    # The base z axis is Rx(n * 45 deg) z; the arrow primitive points along its local +x,
    # so turn +x onto it: a rotation of -90 deg about y, then n * 45 deg about x.
    a = math.radians(45 * s.orientation)
    qx = (math.cos(a / 2), math.sin(a / 2))  # (w, x) about x
    qy = (math.cos(-math.pi / 4), math.sin(-math.pi / 4))  # (w, y) about y
    w = qx[0] * qy[0]
    x = qx[1] * qy[0]
    y = qx[0] * qy[1]
    z = qx[1] * qy[1]
    arrow = ArrowPrimitive(
        pose=Pose(
            position=Vector3(x=base[0], y=base[1], z=base[2]),
            orientation=Quaternion(x=x, y=y, z=z, w=w),
        ),
        shaft_length=edge,
        shaft_diameter=edge * 0.1,
        head_length=edge * 0.3,
        head_diameter=edge * 0.25,
        color=Color(r=0, g=0, b=0, a=1),
    )
    entities.append(SceneEntity(id="servicer", frame_id="client", arrows=[arrow]))
    return SceneUpdate(entities=entities)


class FoxgloveMirror:
    """Logs world telemetry as scenes and events as log lines to one Foxglove context."""

    def __init__(self, context: foxglove.Context, edge: float = 0.40) -> None:
        self.edge = edge
        self.scene = SceneUpdateChannel("/oos/scene", context=context)
        self.log = LogChannel("/oos/events", context=context)

    def world(self, world: msgs.WorldSnapshot, log_ns: int) -> None:
        self.scene.log(scene_update(world, self.edge), log_time=log_ns)

    def event(self, event: msgs.Event, log_ns: int) -> None:
        level = (
            LogLevel.Warning
            if event.kind in ("step_failed", "link_lost", "no_plan")
            else LogLevel.Info
        )
        sec = int(event.time)
        self.log.log(
            Log(
                level=level,
                message=f"{event.kind}: {event.message}",
                name="executive",
                timestamp=Timestamp(sec=sec, nsec=int((event.time - sec) * 1e9)),
            ),
            log_time=log_ns,
        )

    def take(self, topic: str, data: bytes, log_ns: int) -> None:
        """Mirrors one recorded or received message if it is world telemetry or an event."""
        if topic.endswith("tm/world"):
            self.world(msgs.decode(data, msgs.WorldTelemetry).world, log_ns)
        elif topic.endswith("tm/event"):
            self.event(msgs.decode(data, msgs.Event), log_ns)
