"""Checking the workspace model against direct IK + collision (`oos workspace check`).

Samples random (pose kind, module cell offset, face) triples whose face centre lies within
the arm's reach (a sample over all space would agree trivially: most of it is out of
reach), looks each up in the model, and checks it directly with more effort than the build
(more restarts, several gripper rolls, another random seed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from oos.kin_core._core import ArmModel, IkOptions, WorkspaceModel, check_reach_batch
from oos.kin_core.workspace import FACE_DIRECTIONS, Progress


@dataclass(frozen=True)
class CheckReport:
    """Agreement between the model and the direct check over `samples` triples."""

    samples: int
    reachable: int  # by the direct check
    agreement: float
    false_positive: float  # share of samples the model calls reachable and IK does not
    false_negative: float  # share the model calls unreachable and IK reaches
    seconds: float


def sample_within_reach(
    model: WorkspaceModel, arm: ArmModel, n: int, seed: int
) -> NDArray[np.int32]:
    """n rows (kind, dx, dy, dz, face) whose face centre lies within the arm's reach."""
    rng = np.random.default_rng(seed)
    r, edge = model.radius, model.edge
    rows: list[NDArray[np.int32]] = []
    have = 0
    while have < n:
        m = 4 * (n - have) + 64
        kind = rng.integers(0, 64, m)
        d = rng.integers(-r, r + 1, (m, 3))
        face = rng.integers(0, 6, m)
        offset = np.stack([(kind // 8) & 1, ((kind // 8) >> 1) & 1, ((kind // 8) >> 2) & 1], axis=1)
        face_centre = edge * (d + 0.5 * np.asarray(FACE_DIRECTIONS)[face])
        distance = np.linalg.norm(face_centre - 0.5 * edge * offset, axis=1)  # rotation-free
        keep = distance <= arm.reach
        batch = np.column_stack([kind, d, face])[keep].astype(np.int32)
        rows.append(batch)
        have += len(batch)
    return np.concatenate(rows)[:n]


def check_agreement(
    model: WorkspaceModel,
    arm: ArmModel,
    samples: int = 20_000,
    seed: int = 2026,
    max_restarts: int = 100,
    rolls: int = 2,
    progress: Progress | None = None,
) -> CheckReport:
    """Compares table lookups with direct checks over `samples` random triples within reach."""
    import time

    rows = sample_within_reach(model, arm, samples, seed)
    table = np.array(
        [model.quality(int(k), (int(x), int(y), int(z)), int(f)) >= 0 for k, x, y, z, f in rows]
    )
    options = IkOptions()
    options.max_restarts = max_restarts
    options.random_seed = seed
    start = time.perf_counter()
    direct = check_reach_batch(arm, model.edge, rows, rolls, options, 0, progress) >= 0
    seconds = time.perf_counter() - start
    n = len(rows)
    return CheckReport(
        samples=n,
        reachable=int(direct.sum()),
        agreement=float((table == direct).mean()),
        false_positive=float((table & ~direct).sum() / n),
        false_negative=float((~table & direct).sum() / n),
        seconds=seconds,
    )
