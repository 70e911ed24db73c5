"""What never changes about the client: module specs, ports, and the lock-graph nodes.

A port is `(module id, local face name)`; the worker arm's gripper is the port
`WORKER_TOOL`. The lock graph has a node per module plus `SERVICER`, which the anchor and
the gripper (through the module it holds) are joined to.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from oos.executive.world.geometry import Face
from oos.msgs.names import GRIPPER_FACE, WORKER_ARM

Port = tuple[str, str]
INTERFACE = "interface"
SERVICER = "servicer"
WORKER_TOOL: Port = (WORKER_ARM, GRIPPER_FACE)
RESERVED_IDS = frozenset({WORKER_ARM, SERVICER})
"""Names no module may have: the arm's and the servicer's lock-graph node."""


def node_of(port: Port) -> str:
    """Lock-graph node of a port: the module, or SERVICER for the gripper."""
    return SERVICER if port == WORKER_TOOL else port[0]


@dataclass(frozen=True)
class ModuleSpec:
    """What never changes about a module: its id and the kind of each local face.

    `faces[f]` is `INTERFACE` or a payload name (`camera`, `antenna`, ...) for local face f.
    """

    id: str
    faces: tuple[str, str, str, str, str, str] = (INTERFACE,) * 6

    def is_interface(self, local: Face) -> bool:
        """True if local face `local` can lock and be grasped."""
        return self.faces[local] == INTERFACE

    @cached_property
    def payload_faces(self) -> tuple[Face, ...]:
        """The local faces that carry a payload (most modules have none)."""
        return tuple(f for f, kind in enumerate(self.faces) if kind != INTERFACE)
