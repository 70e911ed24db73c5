"""The planner's window on kinematics (paper sections 4-5; docs/domain.md).

`Kinematics` is what the domain asks: the workspace model (which servicer poses reach a
module face), direct IK + collision checks in the current scene, and whether the servicer
body fits. `ArmKinematics` implements it over `kin_core`; tests use a geometric stand-in.

A target is `(cell, face)`: the module cell and the WORLD direction of the face, as a face
index 0..5 in the order `+x -x +y -y +z -z` (`executive.world.geometry.FACE_NAMES`).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Any, Protocol

from oos.executive.world.geometry import Cell, Face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WorldState

Target = tuple[Cell, Face]


class Kinematics(Protocol):
    """Reachability and collision queries; every answer must be deterministic."""

    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        """Servicer poses from which EVERY (module cell, world face direction) target is
        reachable per the workspace model, best rated first (deterministic order). Empty if
        none."""
        ...

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        """Workspace-model lookup for one target."""
        ...

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        """IK + collision check in the current scene (modules in `state`, ignoring module
        `held`); the joint configuration (radians), or None."""
        ...

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        """The servicer body at `pose` overlaps no module."""
        ...

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        """The servicer body at `pose` occupies `cell`: `servicer_fits` is true exactly when
        no module stands in such a cell."""
        ...


SearchScene = Callable[[WorldState, Cell, Face, str | None], Hashable]
"""`search_scene(state, cell, face, held)`: a key for what Get Servicer Position's answer for
one first target depends on in the state (ArmKinematics.search_scene; with it, the planner
remembers targets no servicer pose reaches in a scene: `no_pose.NoPoseMemo`)."""


def optional_part(kin: Kinematics, name: str) -> Any:
    """`kin`'s optional attribute `name` (`search_scene`, `fitting`, `memoises_model_queries`,
    `inverse_complete`, `arm_file`), looked up through the wrappers (`inner`, as
    CachedKinematics and RefusingKinematics have) down to the kinematics that has it; None
    if none has."""
    k: Any = kin
    while k is not None:
        got = getattr(k, name, None)
        if got is not None:
            return got
        k = getattr(k, "inner", None)
    return None


class RefusingKinematics:
    """A `Kinematics` around `inner` that refuses some `confirm` questions (`refuses`), as if
    IK had found no collision-free configuration there; every other answer, and the
    optional parts (`optional_part`), are `inner`'s. The executive
    refuses faces the arm reported it cannot grasp; the motion check refuses steps whose arm
    motion was not found."""

    def __init__(self, inner: Kinematics) -> None:
        self.inner = inner

    def refuses(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> bool:
        """Whether this question is refused whatever `inner` would answer (none here)."""
        return False

    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        return self.inner.poses_reaching(targets)

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        return self.inner.reaches(pose, cell, face)

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        if self.refuses(state, pose, cell, face, held):
            return None
        return self.inner.confirm(state, pose, cell, face, held)

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        return self.inner.servicer_fits(state, pose)

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        return self.inner.body_occupies(pose, cell)


def memoised(kin: Kinematics) -> Kinematics:
    """`kin` itself if it keeps its own scene-independent answers (it says so with a true
    `memoises_model_queries` attribute, as ArmKinematics does), else a CachedKinematics
    around it: one memo layer, not two."""
    return kin if optional_part(kin, "memoises_model_queries") else CachedKinematics(kin)


class CachedKinematics:
    """Memoises the scene-independent queries (`poses_reaching`, `reaches`).

    The workspace model does not depend on where modules are, so its answers are cached
    for the planner's lifetime. `confirm` and `servicer_fits` depend on the scene and are
    passed through uncached.
    """

    def __init__(self, inner: Kinematics) -> None:
        self.inner = inner
        self._poses: dict[tuple[Target, ...], Sequence[ServicerPose]] = {}
        self._reach: dict[tuple[ServicerPose, Cell, Face], bool] = {}

    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        """Cached `Kinematics.poses_reaching` (callers must not mutate the list)."""
        key = tuple(targets)
        got = self._poses.get(key)
        if got is None:
            got = self._poses[key] = self.inner.poses_reaching(key)
        return got

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        """Cached `Kinematics.reaches`."""
        key = (pose, cell, face)
        got = self._reach.get(key)
        if got is None:
            got = self._reach[key] = self.inner.reaches(pose, cell, face)
        return got

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        """Uncached `Kinematics.confirm`."""
        return self.inner.confirm(state, pose, cell, face, held)

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        """Uncached `Kinematics.servicer_fits`."""
        return self.inner.servicer_fits(state, pose)

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        """`Kinematics.body_occupies`."""
        return self.inner.body_occupies(pose, cell)


class SymbolicKinematics:
    """Kinematics that accept every pose and face: the symbolic rules of docs/domain.md
    alone. Planning with it never moves the servicer and runs no IK; replaying a plan with
    it checks everything but reachability. For comparisons with planners that know no arm,
    and for replays where the arm model is not at hand."""

    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        """No pose is needed: every face is reachable from where the servicer is."""
        return []

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        """Always."""
        return True

    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        """Seven zero joints (the steps must carry some)."""
        return (0.0,) * 7

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        """Always."""
        return True

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        """Never: the symbolic servicer has no body."""
        return False
