"""Faults the arm has reported, kept in the executive's world model so that replanning goes
around them (docs/domain.md#replanning): a face that cannot be grasped is never picked again; a
jammed lock is never planned to open."""

from __future__ import annotations

from oos import msgs
from oos.executive.domain.kinematics import Kinematics, RefusingKinematics
from oos.executive.world.geometry import FACE_NAMES, Cell, Face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import Port, WorldState


class KnownFaults:
    """The faults reported so far, in the order they came (jammed locks live in the
    world model itself, `WorldState.jammed`, where the operators read them)."""

    def __init__(self) -> None:
        self.ungraspable: set[Port] = set()
        self._order: list[msgs.Fault] = []

    def record(self, fault: msgs.Fault | None, model: WorldState) -> None:
        """Adds a reported fault (repeats are ignored) and marks it in the model."""
        if fault is None or fault in self._order or isinstance(fault, msgs.MotionCollision):
            return  # a motion collision lasts for its step only: the replan goes round it
        self._order.append(fault)
        if isinstance(fault, msgs.UngraspableFace):
            self.ungraspable.add((fault.face[0], fault.face[1]))
        else:
            model.jammed.add(frozenset({(fault.a[0], fault.a[1]), (fault.b[0], fault.b[1])}))

    def messages(self) -> tuple[msgs.Fault, ...]:
        """The faults as the wire carries them."""
        return tuple(self._order)


class FaultAwareKinematics(RefusingKinematics):
    """A `Kinematics` that refuses to grasp faces known to be ungraspable."""

    def __init__(self, inner: Kinematics, faults: KnownFaults) -> None:
        super().__init__(inner)
        self.faults = faults

    def refuses(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> bool:
        """A pick of a face the arm reported it cannot hold."""
        module = state.occupant.get(cell)
        return held is None and module is not None and self._ungraspable(state, module, face)

    def _ungraspable(self, state: WorldState, module: str, world: Face) -> bool:
        local = FACE_NAMES[state.face_toward(module, world)]
        return (module, local) in self.faults.ungraspable
