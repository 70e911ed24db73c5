"""The servicer body's cells worked out from the arm file's body box by the oracle itself.

The pose definition of docs/servicer_poses.md in numpy: the base at `edge * (cell +
offset / 2)`, turned `orientation * 45` degrees about x; a cell is occupied when the box's
bounds reach into its cube by more than CONTACT. The plan validators of the tests use it
to check the planner's body cells against a second computation (kin_core's rasterisation
is `ArmChecks.body_cells`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from oos.sim.oracle.geometry import Vec

Vec3f = tuple[float, float, float]

CONTACT = 1e-3
"""Metres a body must reach into a cell's cube to occupy it (touching is not occupying)."""


def servicer_body_cells(
    center: Vec3f, size: Vec3f, edge: float
) -> Callable[[dict[str, Any]], list[Vec]]:
    """The cells a servicer body box (`center`, `size`: metres, arm base frame) occupies at
    a pose (JSON form)."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = np.asarray(center) + 0.5 * signs * np.asarray(size)

    def cells(pose: dict[str, Any]) -> list[Vec]:
        a = np.deg2rad(45 * pose["orientation"])
        turn = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        base = edge * (np.asarray(pose["cell"]) + 0.5 * np.asarray(pose.get("offset", (0, 0, 0))))
        world = corners @ turn.T + base
        lo = np.floor((world.min(axis=0) + CONTACT) / edge + 0.5).astype(int)
        hi = np.ceil((world.max(axis=0) - CONTACT) / edge + 0.5).astype(int) - 1
        return [(int(i), int(j), int(k)) for i in range(lo[0], hi[0] + 1)
                for j in range(lo[1], hi[1] + 1) for k in range(lo[2], hi[2] + 1)]  # fmt: skip

    return cells
