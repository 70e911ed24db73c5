"""The real `Kinematics`: the workspace model, then IK + FCL collision in the current scene.

This is the paper's section 4 in code: the workspace model (kin_core.WorkspaceModel) proposes,
the kinematics (kin_core.GraspConfirmer: IK with a collision scene) confirms. A confirmation
reads the modules near the arm base (within reach) from a kin_core.CellOccupancy that the
world state keeps in step with every move and undo, so its cost depends on the
neighbourhood, never on the size of the satellite; answers are kept per problem (pose
class, target relative to the base, the scene), which makes backtracking cheap.

Scene: every module near the base is a box; the module being grasped (at pick) or carried
(at place, at its target cell) is tagged so that only the tool may touch it; each payload face
adds a keep-out box over the cell in front of it. The carried module's own payload keep-outs
are not modelled (they move with it; checking that is motion planning, paper section 4).

The parts: the model's own tables (`model_tables`), its pose answers made lazily
(`pose_answers`), the occupancy copy (`occupancy_mirror`); `arm_files` makes one of these
for a scenario.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterator, Sequence

import numpy as np

from oos import kin_core
from oos.executive.domain.kinematics import Target
from oos.executive.domain.model_tables import (
    ANSWERS_KEPT,
    body_offsets,
    face_boxes,
    model_answers,
    pose_kind,
    reachable_targets,
)
from oos.executive.domain.occupancy_mirror import OccupancyMirror
from oos.executive.domain.pose_answers import LazyPoses, PoseAnswer
from oos.executive.world.geometry import Cell, Face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import WorldState

FIT_SINGLY = 4
"""The first poses of a workspace answer that `ArmKinematics.fitting` checks one by one."""
FIT_CHUNK = 32
"""Rows of a workspace answer `ArmKinematics.fitting` checks in its first kin_core call."""
FIT_CHUNK_GROWTH = 4
"""How many times larger each next chunk is than the one before."""


class ArmKinematics:
    """`Kinematics` over kin_core for one arm and one workspace model (deterministic).

    For one thread: it keeps a copy of the occupancy of the last state it was asked about,
    which that state's moves update (a planner on another thread needs its own). The tables
    derived from the workspace model alone are shared by every instance over the model, on
    any thread: the reachable set is made once and only read; pose-query answers are filled
    in lazily, where two threads can at worst ask the model the same question twice."""

    memoises_model_queries = True
    """poses_reaching keeps its answers (per relative shape) and reaches is a lookup in the
    model's reachable set: the planner needs no CachedKinematics around this."""
    inverse_complete = True
    """poses_reaching lists every pose of the model that reaches the targets (not a ranked
    few), so the infeasibility proofs may conclude from it that no pose serves."""

    def __init__(
        self, arm: kin_core.ArmFile, model: kin_core.WorkspaceModel, scene_restarts: int = 3
    ) -> None:
        """`scene_restarts`: IK restarts when the model's own configuration collides in the
        scene and the elbow swivel proof cannot show that every configuration does; past
        them the face counts as blocked (deterministic, and bounded in time; docs/planner.md,
        "Knobs" and "Limits")."""
        self.arm_file = arm
        self.arm = arm.model
        self.model = model
        self.edge = model.edge
        options = kin_core.IkOptions()
        options.max_restarts = scene_restarts
        self.confirmer = kin_core.GraspConfirmer(self.arm, model, options)
        self._reachable = reachable_targets(model)
        self._relative = model_answers(model)
        self._mirror: OccupancyMirror | None = None
        self._body = body_offsets(self.arm, model)  # _body_offsets' answers, shared

    # -- the workspace model -------------------------------------------------------------
    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        """Poses reaching every target per the workspace model, best rated first.

        The model is the same at every cell and its ranking (quality, pose kind, cell
        order) is unchanged by a shift, so answers are kept per target set relative to its
        first cell and shifted back: plans ask about the same few shapes again and again.
        Like the model's other derived tables, they are shared by every ArmKinematics over
        the model (`model_tables.model_answers`).
        """
        c0 = targets[0][0]
        x, y, z = c0
        rel = tuple([((c[0] - x, c[1] - y, c[2] - z), f) for c, f in targets])
        answers = self._relative
        answer = answers.get(rel)
        if answer is None:
            if len(answers) >= ANSWERS_KEPT:
                answers.clear()
            empty = len(rel) > 1 and not self._boxes_meet(rel)
            answer = answers[rel] = PoseAnswer(self.model, rel, empty)
        return LazyPoses(answer, c0)

    def _boxes_meet(self, targets: Sequence[Target]) -> bool:
        """Whether the bounding boxes of the base cells reaching each of two or more targets
        overlap: if not, no pose reaches them all (a necessary condition, so the answer is
        exact)."""
        boxes = face_boxes(self.model)
        (x, y, z), f = targets[0]
        (ax, ay, az), (bx, by, bz) = boxes[f]
        lx, ly, lz, hx, hy, hz = x + ax, y + ay, z + az, x + bx, y + by, z + bz
        for (x, y, z), f in targets[1:]:
            (ax, ay, az), (bx, by, bz) = boxes[f]
            lx, ly, lz = max(lx, x + ax), max(ly, y + ay), max(lz, z + az)
            hx, hy, hz = min(hx, x + bx), min(hy, y + by), min(hz, z + bz)
            if lx > hx or ly > hy or lz > hz:
                return False
        return True

    def reaches(self, pose: ServicerPose, cell: Cell, face: Face) -> bool:
        """Workspace-model lookup for one target, relative to the pose's cell (the model is
        the same at every cell)."""
        c = pose.cell
        d = (cell[0] - c[0], cell[1] - c[1], cell[2] - c[2])
        return (pose.offset, pose.orientation, d, face) in self._reachable

    # -- the scene -----------------------------------------------------------------------
    def confirm(
        self, state: WorldState, pose: ServicerPose, cell: Cell, face: Face, held: str | None
    ) -> tuple[float, ...] | None:
        """IK + collision for grasping `face` of the module at `cell` from `pose`; the joints.

        The scene is the modules near the pose's base cell, the held module left out where
        it was (GraspConfirmer.scene_near); the answer is kept per problem, posed relative to
        the base cell, so two problems that differ by a whole-cell shift are one, and per
        question until the occupancy next changes (`OccupancyMirror.confirmed`).
        """
        mirror = self._mirror
        if mirror is None or mirror.state is not state:  # (_mirror_of's test, written out)
            mirror = self._mirror_of(state)
        key = (pose, cell, face, held)
        if key in mirror.confirmed:
            return mirror.confirmed[key]
        exclude = -1 if held is None else mirror.id(held)
        occupancy = mirror.near(pose.cell)
        found = self.confirmer.confirm_near(
            occupancy, pose_kind(pose), pose.cell, cell, face, exclude
        )
        answer = mirror.confirmed[key] = None if found is None else tuple(found.tolist())
        return answer

    def tool_blocked(self, state: WorldState, cell: Cell, face: Face, held: str | None) -> bool:
        """Whether the tool, grasping `face` of the module at `cell`, would lie in another
        module or in front of a payload (GraspConfirmer.tool_blocked): then `confirm` says
        no from every pose, and Get Servicer Position need ask no more. Kept until the
        occupancy next changes, like `confirm`'s answers."""
        mirror = self._mirror_of(state)
        key = (cell, face, held)
        blocked = mirror.tool_blocked.get(key)
        if blocked is None:
            exclude = -1 if held is None else mirror.id(held)
            occupancy = mirror.near(cell)
            blocked = mirror.tool_blocked[key] = self.confirmer.tool_blocked(
                occupancy, cell, face, exclude
            )
        return blocked

    def _mirror_of(self, state: WorldState) -> OccupancyMirror:
        """The occupancy of `state`, kept in step with it from the first question about it
        on (the previous state asked about is let go)."""
        mirror = self._mirror
        if mirror is None or mirror.state is not state:
            if mirror is not None:
                mirror.state.unwatch(mirror)
            mirror = self._mirror = OccupancyMirror(state, self.confirmer.reach_cells)
            state.watch(mirror)
        return mirror

    def search_scene(self, state: WorldState, cell: Cell, face: Face, held: str | None) -> Hashable:
        """Everything of `state` that Get Servicer Position's answer for the target (`cell`,
        `face`) with `held` carried can depend on, relative to `cell`: the modules (payload
        directions, whether held) in the box of base cells of the poses reaching the face,
        widened by the reach of `confirm` and `servicer_fits` (`reach_cells`). The model is
        the same at every cell, so equal keys mean equal answers anywhere. The box can hold
        hundreds of modules: the occupancy copy lists them (`CellOccupancy.box_signature`,
        about 10x faster than a set of them made here)."""
        (ax, ay, az), (bx, by, bz) = face_boxes(self.model)[face]
        x, y, z = cell
        lo, hi = (x + ax, y + ay, z + az), (x + bx, y + by, z + bz)
        mirror = self._mirror_of(state)
        n = self.confirmer.reach_cells
        signature = mirror.around(lo, hi).box_signature(
            (lo[0] - n, lo[1] - n, lo[2] - n),
            (hi[0] + n, hi[1] + n, hi[2] + n),
            cell,
            -1 if held is None else mirror.id(held),
        )
        return face, signature

    def search_scene_near(
        self, state: WorldState, cell: Cell, face: Face, held: str | None
    ) -> Hashable:
        """The part of `search_scene`'s key in the 3 x 3 x 3 cells around `cell` (those of
        them inside its box): a few modules where the whole key may list hundreds, and equal
        whole keys have equal parts (the no-pose memo files keys under it). Listed by the
        occupancy copy, like the whole key (in Python it was a sixth of a long plan)."""
        (ax, ay, az), (bx, by, bz) = face_boxes(self.model)[face]
        n = self.confirmer.reach_cells
        x, y, z = cell
        mirror = self._mirror_of(state)
        signature = mirror.near(cell).box_signature(
            (x + max(-1, ax - n), y + max(-1, ay - n), z + max(-1, az - n)),
            (x + min(1, bx + n), y + min(1, by + n), z + min(1, bz + n)),
            cell,
            -1 if held is None else mirror.id(held),
        )
        return face, signature

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        """No module stands in a cell the servicer body at `pose` occupies (`body_cells`:
        invariant 1 of docs/domain.md as the plan validators check it)."""
        mirror = self._mirror
        if mirror is None or mirror.state is not state:  # (as in confirm)
            mirror = self._mirror_of(state)
        fits = mirror.fits.get(pose)
        if fits is None:
            occupancy = mirror.near(pose.cell)
            fits = mirror.fits[pose] = self.confirmer.body_fits(
                occupancy, pose_kind(pose), pose.cell
            )
        return fits

    def fitting(self, state: WorldState, poses: Sequence[ServicerPose]) -> Iterator[ServicerPose]:
        """The poses of `poses` (as `poses_reaching` returned them) where the servicer body
        fits (`servicer_fits`), in their order, as a lazy stream; the state must be the same
        whenever it advances.

        Get Servicer Position filters answers of a thousand poses and more so, and a plan
        that finds a pose usually reads only the first few: the first `FIT_SINGLY` poses
        are checked one by one (`servicer_fits`: answers already known cost a lookup), the
        rest of the rows of a `LazyPoses` in kin_core (`body_fits_rows`), a chunk at a time,
        each `FIT_CHUNK_GROWTH` times larger than the one before, where one Python call per
        pose cost far more than the check. A ServicerPose is made only of a row that fits,
        noted in the mirror's `fits` so that `servicer_fits` on it is a lookup. Any other
        sequence is checked pose by pose."""
        if not isinstance(poses, LazyPoses):
            for p in poses:
                if self.servicer_fits(state, p):
                    yield p
            return
        rows = poses.rows()
        start = min(FIT_SINGLY, len(rows))
        for i in range(start):
            p = poses.pose(i)
            if self.servicer_fits(state, p):
                yield p
        box = poses.bounds()
        if box is None:  # no rows
            return
        origin, size = poses.origin, FIT_CHUNK
        while start < len(rows):
            stop = start + size
            occupancy = self._mirror_of(state).around(*box)
            fits = self.confirmer.body_fits_rows(occupancy, rows[start:stop], origin)
            for i in np.flatnonzero(fits).tolist():
                p = poses.pose(start + i)
                self._mirror_of(state).fits[p] = True  # (the mirror of the state as it is now)
                yield p
            start, size = stop, size * FIT_CHUNK_GROWTH

    def body_cells(self, pose: ServicerPose) -> list[Cell]:
        """Cells the servicer body occupies: those whose cube its bounding box reaches into by
        more than the contact tolerance (flush is not inside), in cell order (what
        `servicer_fits` checks; plan validators ask it too)."""
        c = pose.cell
        offsets = self.confirmer.body_cells(pose_kind(pose))
        return [(c[0] + i, c[1] + j, c[2] + k) for i, j, k in offsets]

    def body_occupies(self, pose: ServicerPose, cell: Cell) -> bool:
        """`cell` is one of `body_cells(pose)`: a lookup of its offset from the pose's cell
        among the body's offsets for the pose's kind (read from kin_core once per kind)."""
        c = pose.cell
        return (cell[0] - c[0], cell[1] - c[1], cell[2] - c[2]) in self._body_offsets(pose)

    def _body_offsets(self, pose: ServicerPose) -> frozenset[Cell]:
        kind = pose_kind(pose)
        got = self._body.get(kind)
        if got is None:
            cells = self.confirmer.body_cells(kind)
            got = self._body[kind] = frozenset((d[0], d[1], d[2]) for d in cells)
        return got
