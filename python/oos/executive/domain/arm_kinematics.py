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
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import lru_cache
from pathlib import Path
from typing import overload

import numpy as np
from numpy.typing import NDArray

from oos import kin_core
from oos.data import DEFAULT_ARM as DEFAULT_ARM_NAME
from oos.data import packaged_arm
from oos.executive.scenario.loader import Scenario
from oos.executive.world.geometry import Cell, Face, world_face
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WorldState, block_of
from oos.kin_core import workspace
from oos.kin_core.workspace import offset_vector

Target = tuple[Cell, Face]
_NO_ROWS: NDArray[np.int32] = np.zeros((0, 5), dtype=np.int32)
_OFFSETS: tuple[Cell, ...] = tuple(offset_vector(o) for o in range(8))
_KIND_BASE = {v: 8 * o for o, v in enumerate(_OFFSETS)}  # offset -> 8 * its index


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

    def __init__(
        self, arm: kin_core.ArmFile, model: kin_core.WorkspaceModel, scene_restarts: int = 3
    ) -> None:
        """`scene_restarts`: IK restarts when the model's own configuration collides in the
        scene and the elbow swivel proof cannot show that every configuration does; past
        them the face counts as blocked (deterministic, and bounded in time; docs/planner.md
        has how many faces each setting finds)."""
        self.arm_file = arm
        self.arm = arm.model
        self.model = model
        self.edge = model.edge
        options = kin_core.IkOptions()
        options.max_restarts = scene_restarts
        self.confirmer = kin_core.GraspConfirmer(self.arm, model, options)
        self._reachable = _reachable_targets(model)
        self._relative = _model_answers(model)
        self._mirror: _Mirror | None = None

    # -- the workspace model -------------------------------------------------------------
    def poses_reaching(self, targets: Sequence[Target]) -> Sequence[ServicerPose]:
        """Poses reaching every target per the workspace model, best rated first.

        The model is the same at every cell and its ranking (quality, pose kind, cell
        order) is unchanged by a shift, so answers are kept per target set relative to its
        first cell and shifted back: plans ask about the same few shapes again and again.
        Like the model's other derived tables, they are shared by every ArmKinematics over
        the model (`_model_answers`).
        """
        c0 = targets[0][0]
        x, y, z = c0
        rel = tuple([((c[0] - x, c[1] - y, c[2] - z), f) for c, f in targets])
        answers = self._relative
        answer = answers.get(rel)
        if answer is None:
            if len(answers) >= _ANSWERS_KEPT:
                answers.clear()
            empty = len(rel) > 1 and not self._boxes_meet(rel)
            answer = answers[rel] = _Answer(self.model, rel, empty)
        return _LazyPoses(answer, c0)

    def _boxes_meet(self, targets: Sequence[Target]) -> bool:
        """Whether the bounding boxes of the base cells reaching each of two or more targets
        overlap: if not, no pose reaches them all (a necessary condition, so the answer is
        exact)."""
        boxes = _face_boxes(self.model)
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
        question until the occupancy next changes (`_Mirror.confirmed`).
        """
        mirror = self._mirror
        if mirror is None or mirror.state is not state:  # (_mirror_of's test, written out)
            mirror = self._mirror_of(state)
        key = (pose, cell, face, held)
        if key in mirror.confirmed:
            return mirror.confirmed[key]
        exclude = -1 if held is None else mirror.id(held)
        occupancy = mirror.near(pose.cell)
        found = self.confirmer.confirm_near(occupancy, _kind(pose), pose.cell, cell, face, exclude)
        answer = mirror.confirmed[key] = None if found is None else tuple(found.tolist())
        return answer

    def _mirror_of(self, state: WorldState) -> _Mirror:
        """The occupancy of `state`, kept in step with it from the first question about it
        on (the previous state asked about is let go)."""
        mirror = self._mirror
        if mirror is None or mirror.state is not state:
            if mirror is not None:
                mirror.state.unwatch(mirror)
            mirror = self._mirror = _Mirror(state, self.confirmer.reach_cells)
            state.watch(mirror)
        return mirror

    def servicer_fits(self, state: WorldState, pose: ServicerPose) -> bool:
        """No module stands in a cell the servicer body at `pose` occupies (`body_cells`:
        invariant 1 of docs/domain.md as the plan validators check it)."""
        mirror = self._mirror
        if mirror is None or mirror.state is not state:  # (as in confirm)
            mirror = self._mirror_of(state)
        fits = mirror.fits.get(pose)
        if fits is None:
            occupancy = mirror.near(pose.cell)
            fits = mirror.fits[pose] = self.confirmer.body_fits(occupancy, _kind(pose), pose.cell)
        return fits

    def body_cells(self, pose: ServicerPose) -> list[Cell]:
        """Cells the servicer body occupies: those whose cube its bounding box reaches into by
        more than the contact tolerance (flush is not inside), in cell order (what
        `servicer_fits` checks; plan validators ask it too)."""
        c = pose.cell
        offsets = self.confirmer.body_cells(_kind(pose))
        return [(c[0] + i, c[1] + j, c[2] + k) for i, j, k in offsets]


@lru_cache(maxsize=8)
def _reachable_targets(model: kin_core.WorkspaceModel) -> frozenset[tuple[Cell, int, Cell, Face]]:
    """Every (pose offset, orientation, target cell relative to the pose's, face) the model
    reaches: a few thousand, read from the model once (about 7 ms for the LWR's) so that
    `reaches` is a set lookup. A fact of the model alone, shared by every ArmKinematics."""
    out = set()
    for kind in range(kin_core.POSE_KINDS):
        offset = _OFFSETS[kind // 8]
        for d, face, _ in model.faces_reachable((0, 0, 0), kind // 8, kind % 8):
            out.add((offset, kind % 8, (d[0], d[1], d[2]), face))
    return frozenset(out)


_ANSWERS_KEPT = 4096
"""Workspace queries kept per model (a plan asks about a hundred shapes; an answer holds at
most the poses reaching one face, some 25 kB): past it they start anew."""


@lru_cache(maxsize=8)
def _model_answers(model: kin_core.WorkspaceModel) -> dict[tuple[Target, ...], _Answer]:
    """The workspace queries asked of `model` so far, by target set relative to its first
    cell: facts of the model alone (they do not depend on the scene), so every
    ArmKinematics over the model shares them."""
    return {}


@lru_cache(maxsize=8)
def _face_boxes(model: kin_core.WorkspaceModel) -> tuple[tuple[Cell, Cell], ...]:
    """Per face, the bounds of the base cells (relative to the module) of the poses reaching
    it: facts of the model alone, so shared by every ArmKinematics over it."""
    out = []
    for face in range(6):
        rows = model.poses_reaching_all([((0, 0, 0), face)])[0]
        if len(rows) == 0:
            out.append(((1, 1, 1), (0, 0, 0)))  # an empty box
            continue
        lo, hi = rows[:, :3].min(axis=0).tolist(), rows[:, :3].max(axis=0).tolist()
        out.append(((lo[0], lo[1], lo[2]), (hi[0], hi[1], hi[2])))
    return tuple(out)


def _kind(pose: ServicerPose) -> int:
    """The pose's kind as kin_core numbers it: 8 * offset index + orientation."""
    return _KIND_BASE[pose.offset] + pose.orientation


_Question = tuple[ServicerPose, Cell, Face, str | None]
"""A confirmation asked: pose, target cell and face, held module."""

_COPY_AT_ONCE = 256
"""Clients of up to this many occupied cells are copied whole at the first question (one
call); larger ones block by block, as questions reach them."""


class _Mirror:
    """A kin_core.CellOccupancy kept in step with one WorldState (its OccupancyWatcher).

    A large client is copied only where questions reach: the first question about a base
    cell copies the state's blocks within `reach` cells of it, and from then on every change
    in a copied block is passed on, so the copy costs what the plan looks at, not the size
    of the client. Modules are numbered in the order first seen, payloads are direction
    bits.

    It also keeps the answers given about this occupancy (`confirmed`, `fits`) until the
    next change: a plan asks the same question twice in a row (Get Servicer Position
    confirms a pose, then the operator on it asks for its joints)."""

    def __init__(self, state: WorldState, reach: int) -> None:
        self.state = state
        self.occupancy = kin_core.CellOccupancy()
        self.ids: dict[str, int] = {}
        self._reach = reach
        self._blocks: set[Cell] = set()  # copied
        self._bases: set[Cell] = set()  # base cells whose surroundings are copied
        self._whole = len(state.occupant) <= _COPY_AT_ONCE
        self.confirmed: dict[_Question, tuple[float, ...] | None] = {}
        self.fits: dict[ServicerPose, bool] = {}
        if self._whole:
            self._copy(state.occupant)

    def id(self, module: str) -> int:
        """The module's number in the copy."""
        return self.ids.setdefault(module, len(self.ids))

    def near(self, base: Cell) -> kin_core.CellOccupancy:
        """The copy, with every cell within `reach` of `base` (on each axis) in it."""
        if not self._whole and base not in self._bases:
            n = self._reach
            lo, hi = (
                block_of((base[0] - n, base[1] - n, base[2] - n)),
                block_of((base[0] + n, base[1] + n, base[2] + n)),
            )
            for bx in range(lo[0], hi[0] + 1):
                for by in range(lo[1], hi[1] + 1):
                    for bz in range(lo[2], hi[2] + 1):
                        if (bx, by, bz) not in self._blocks:
                            self._blocks.add((bx, by, bz))
                            self._copy(self.state.blocks.get((bx, by, bz), {}))
            self._bases.add(base)
        return self.occupancy

    def _forget(self) -> None:
        self.confirmed.clear()
        self.fits.clear()

    def _copy(self, members: dict[Cell, str]) -> None:
        if not members:
            return
        specs, rot_of = self.state.specs, self.state.rot_of
        self.occupancy.occupy_all(
            np.array(list(members), dtype=np.int32).reshape(-1, 3),
            np.array([self.id(m) for m in members.values()], dtype=np.int32),
            np.array(
                [_payload_bits(specs[m].faces, rot_of[m]) for m in members.values()],
                dtype=np.uint32,
            ),
        )

    def occupy(self, cell: Cell, module: str, rot: int) -> None:
        self._forget()
        if self._whole or block_of(cell) in self._blocks:
            bits = _payload_bits(self.state.specs[module].faces, rot)
            self.occupancy.occupy(cell, self.id(module), bits)

    def vacate(self, cell: Cell) -> None:
        self._forget()
        if self._whole or block_of(cell) in self._blocks:
            self.occupancy.vacate(cell)


@lru_cache(maxsize=4096)
def _payload_bits(faces: tuple[str, ...], rot: int) -> int:
    """Bit w set for each world direction w that a payload face of a module with face kinds
    `faces` and rotation `rot` points in: all the scene needs of a module's faces."""
    return sum(1 << world_face(rot, local) for local, kind in enumerate(faces) if kind != INTERFACE)


class _Answer:
    """One workspace query (targets relative to the first one's cell), asked of the model
    only as far as needed: whether any pose reaches them all (cheap), or the ranked rows."""

    def __init__(
        self, model: kin_core.WorkspaceModel, rel: tuple[Target, ...], empty: bool
    ) -> None:
        self._model = model
        self._rel = rel
        self._rows: NDArray[np.int32] | None = _NO_ROWS if empty else None
        self._any: bool | None = False if empty else None

    def any(self) -> bool:
        if self._any is None:
            if self._rows is not None:
                self._any = len(self._rows) > 0
            else:
                self._any = self._model.any_pose_reaches_all(list(self._rel))
        return self._any

    def rows(self) -> NDArray[np.int32]:
        if self._rows is None:
            self._rows = (
                _NO_ROWS
                if self._any is False
                else self._model.poses_reaching_all(list(self._rel))[0]
            )
        return self._rows


class _LazyPoses(Sequence[ServicerPose]):
    """The model's ranked candidates (rows relative to `origin`), turned into ServicerPose
    only when looked at: the heuristics read a few of the first, of sets that can hold
    thousands."""

    def __init__(self, answer: _Answer, origin: Cell) -> None:
        self._answer = answer
        self._origin = origin
        self._made: dict[int, ServicerPose] = {}

    def __bool__(self) -> bool:
        return self._answer.any()

    def __len__(self) -> int:
        return len(self._answer.rows())

    @overload
    def __getitem__(self, i: int) -> ServicerPose: ...

    @overload
    def __getitem__(self, i: slice) -> list[ServicerPose]: ...

    def __getitem__(self, i: int | slice) -> ServicerPose | list[ServicerPose]:
        rows = self._answer.rows()
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(rows)))]
        if i < 0:
            i += len(rows)
        if not 0 <= i < len(rows):
            raise IndexError(i)
        return self._at(rows, i)

    def __iter__(self) -> Iterator[ServicerPose]:
        rows = self._answer.rows()
        for i in range(len(rows)):
            yield self._at(rows, i)

    def _at(self, rows: NDArray[np.int32], i: int) -> ServicerPose:
        """Row i (in range) as a pose, made once."""
        made = self._made.get(i)
        if made is None:
            x, y, z, o, n = rows[i].tolist()
            c = self._origin
            made = self._made[i] = ServicerPose.trusted(
                (x + c[0], y + c[1], z + c[2]), _OFFSETS[o], n
            )
        return made


DEFAULT_ARM = packaged_arm(DEFAULT_ARM_NAME)


def arm_path(scenario: Scenario) -> Path:
    """The scenario's arm file: as written if it exists (relative to the working directory),
    else relative to the scenario's folder or one of its parents (the repository root); the
    LWR 4+ when the scenario names none."""
    if scenario.arm is None:
        return DEFAULT_ARM
    p = Path(scenario.arm)
    if p.is_absolute() or p.exists():
        return p
    for base in Path(scenario.path).resolve().parents:
        if (base / p).exists():
            return base / p
    raise ValueError(f"{scenario.path}: arm: no such file {scenario.arm!r}")


def kinematics_for(scenario: Scenario, db: Path | None = None) -> ArmKinematics:
    """The real kinematics of a scenario: its arm, and the workspace model for its cell edge
    from the cache (`db`, default $OOS_CACHE_DIR), built on first use."""
    arm = kin_core.load_arm(arm_path(scenario))
    settings = workspace.BuildSettings(edge=scenario.edge)
    model, _ = workspace.load_or_build(arm, db or workspace.default_db_path(), settings)
    return ArmKinematics(arm, model)
