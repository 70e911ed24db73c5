"""The real arm's answers to the oracle's kinematic questions, from oos.kin_core directly.

Reach is the workspace model's forward lookup for the pose, then inverse kinematics with a
collision check in the oracle's own scene (a `kin_core.CellOccupancy` filled from the
oracle's world: every module a box, payload faces keep-out boxes, the carried module left
out where it was). The servicer body's cells are the arm file's body box as kin_core
rasterises it. Nothing here goes through the executive's kinematics adapter.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from oos import kin_core
from oos.kin_core import workspace
from oos.sim.oracle.checks import BodyFn, Joints
from oos.sim.oracle.geometry import DIRECTIONS, FACES, Vec, cell_of
from oos.sim.oracle.world import World

IK_RESTARTS = 3
"""IK restarts when the model's own configuration collides in the scene: what the planner
allows itself (so the oracle finds the configurations the planner found)."""


def pose_kind(pose: dict[str, Any]) -> int:
    """The pose's kind as kin_core numbers it: 8 * offset index + orientation."""
    off = cell_of(pose.get("offset", (0, 0, 0)))
    return 8 * workspace.offset_index(off) + int(pose.get("orientation", 0))


class ArmChecks:
    """`Kinematics` of one arm file at one cell edge (the workspace model from the cache,
    built on first use)."""

    def __init__(
        self, arm: kin_core.ArmFile, model: kin_core.WorkspaceModel, body: BodyFn | None = None
    ) -> None:
        """`body`: the servicer body's cells worked out elsewhere (`servicer_body_cells`,
        the numpy geometry), instead of kin_core's rasterisation."""
        self.arm = arm
        self.model = model
        self._body_fn = body
        options = kin_core.IkOptions()
        options.max_restarts = IK_RESTARTS
        self.confirmer = kin_core.GraspConfirmer(arm.model, model, options)
        self._body: dict[int, list[Vec]] = {}

    @classmethod
    def for_arm(cls, arm_path: str | Path, edge: float, db: Path | None = None) -> ArmChecks:
        """The checks of the arm file at `arm_path` for cells of `edge` metres (workspace
        cache `db`, default $OOS_CACHE_DIR)."""
        arm = kin_core.load_arm(arm_path)
        settings = workspace.BuildSettings(edge=edge)
        model, _ = workspace.load_or_build(arm, db or workspace.default_db_path(), settings)
        return cls(arm, model)

    def reach(self, world: World, cell: Vec, direction: Vec, held: str | None) -> Joints | str:
        """Workspace model, then IK + collision in `world` (held module left out)."""
        pose = world.pose
        base = cell_of(pose["cell"])
        kind, face = pose_kind(pose), DIRECTIONS.index(direction)
        if not self.model.reaches(base, kind // 8, kind % 8, cell, face):
            return f"outside the workspace from servicer pose {pose}"
        ids = {m: i for i, m in enumerate(sorted(world.at))}
        found = self.confirmer.confirm_near(
            occupancy(world, ids), kind, base, cell, face, -1 if held is None else ids[held]
        )
        if found is None:
            return f"no collision-free IK from servicer pose {pose}"
        return tuple(float(q) for q in np.asarray(found).tolist())

    def body_cells(self, pose: dict[str, Any]) -> Sequence[Vec]:
        """The cells the servicer body occupies at `pose`."""
        if self._body_fn is not None:
            return self._body_fn(pose)
        kind = pose_kind(pose)
        rel = self._body.get(kind)
        if rel is None:
            rel = self._body[kind] = [cell_of(d) for d in self.confirmer.body_cells(kind)]
        c = cell_of(pose["cell"])
        return [(c[0] + d[0], c[1] + d[1], c[2] + d[2]) for d in rel]


def occupancy(world: World, ids: dict[str, int], held: str | None = None) -> kin_core.CellOccupancy:
    """The world as kin_core's scene source: each module's number (`ids`) in its cell, with
    a bit per world direction a payload face of it points in; `held` left out (a module the
    arm carries is no obstacle of its own path)."""
    occ = kin_core.CellOccupancy()
    mods = sorted(m for m in world.at if m != held)
    if mods:
        bits = [
            sum(1 << DIRECTIONS.index(world.world(m, f)) for f in world.payload[m] if f in FACES)
            for m in mods
        ]
        occ.occupy_all(
            np.array([world.at[m] for m in mods], dtype=np.int32).reshape(-1, 3),
            np.array([ids[m] for m in mods], dtype=np.int32),
            np.array(bits, dtype=np.uint32),
        )
    return occ
