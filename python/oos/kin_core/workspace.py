"""The workspace description (paper section 5), cached in one SQLite file.

A model is keyed by a content hash of the arm description, the cell edge and the build
parameters: a changed arm file gets a new key and a fresh build, never a stale model. The
stored table carries its own SHA-256; a row that does not match it, or a file that is not a
database, is reported and rebuilt, never used.

How to call it::

    arm = kin_core.load_arm(oos.data.packaged_arm("lwr4"))
    model, info = kin_core.workspace.load_or_build(arm, db=default_db_path())
    model.poses_reaching((2, 0, 0), FACES.index("-y"))

Conventions (faces, offsets, orientations, pose kinds) are in docs/servicer_poses.md and
cpp/kin_core/include/kin_core/servicer_pose.hpp.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import sqlite3
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from oos.kin_core._core import WorkspaceBuildParameters, WorkspaceModel, WorkspaceModelBuilder
from oos.kin_core.arm_file import ArmFile
from oos.msgs.names import FACES as FACES  # face index -> name, for this module's callers

FACE_DIRECTIONS = ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1))
MODEL_VERSION = 2  # bump when the build's meaning or storage changes: old rows are ignored

log = logging.getLogger("oos.workspace")
Progress = Callable[[int, int], None]


class WorkspaceCacheError(ValueError):
    """The cache file cannot be used (not a database, or a table that fails its checksum)."""


@dataclass(frozen=True)
class BuildSettings:
    """What a model depends on besides the arm; every field is part of the cache key."""

    edge: float = 0.40
    max_restarts: int = 30
    random_seed: int = 1

    def parameters(self, threads: int = 0) -> WorkspaceBuildParameters:
        p = WorkspaceBuildParameters()
        p.edge = self.edge
        p.max_restarts = self.max_restarts
        p.random_seed = self.random_seed
        p.threads = threads
        return p


@dataclass(frozen=True)
class BuildInfo:
    """Where a model came from: built now (with what reason and stats) or read from cache."""

    key: str
    built: bool
    reason: str
    seconds: float
    ik_calls: int
    targets: int
    reachable: int  # (kind, cell offset, face) entries reachable over all 64 pose kinds


def offset_index(offset: tuple[int, int, int]) -> int:
    """Index 0..7 of a half-cell offset (0/1 per axis): ox + 2 oy + 4 oz."""
    ox, oy, oz = offset
    return ox + 2 * oy + 4 * oz


def offset_vector(index: int) -> tuple[int, int, int]:
    """The half-cell offset (0/1 per axis) of index 0..7."""
    return (index & 1, (index >> 1) & 1, (index >> 2) & 1)


def default_db_path() -> Path:
    """$OOS_CACHE_DIR/workspace.sqlite, else ~/.cache/oos/workspace.sqlite."""
    base = os.environ.get("OOS_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "oos"
    )
    return Path(base) / "workspace.sqlite"


def cache_key(arm: ArmFile, settings: BuildSettings) -> str:
    """SHA-256 over the arm's content hash, the settings and the model version."""
    raw = json.dumps(
        {"arm": arm.content_hash, "settings": asdict(settings), "version": MODEL_VERSION},
        sort_keys=True,
    )
    return hashlib.sha256(raw.encode()).hexdigest()


TABLE = f"workspace_models_v{MODEL_VERSION}"
_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS {TABLE} (
    key TEXT PRIMARY KEY,
    arm_name TEXT NOT NULL,
    arm_hash TEXT NOT NULL,
    settings TEXT NOT NULL,
    radius INTEGER NOT NULL,
    dof INTEGER NOT NULL,
    classes BLOB NOT NULL,
    joints BLOB NOT NULL,
    sha256 TEXT NOT NULL,
    stats TEXT NOT NULL,
    created REAL NOT NULL
)
"""


def _digest(classes: bytes, joints: bytes) -> str:
    return hashlib.sha256(classes + b"|" + joints).hexdigest()


def _connect(db: Path) -> sqlite3.Connection:
    db.parent.mkdir(parents=True, exist_ok=True)
    con = sqlite3.connect(db, timeout=30)
    try:
        con.execute(_SCHEMA)
    except sqlite3.DatabaseError as e:
        con.close()
        raise WorkspaceCacheError(f"{db}: not a usable SQLite database ({e})") from e
    return con


def read_model(db: Path, key: str, edge: float) -> WorkspaceModel | None:
    """The cached model for `key`, None when absent; WorkspaceCacheError when damaged."""
    if not db.exists():
        return None
    con = _connect(db)
    try:
        row = con.execute(
            f"SELECT radius, dof, classes, joints, sha256 FROM {TABLE} WHERE key = ?", (key,)
        ).fetchone()
    except sqlite3.DatabaseError as e:
        raise WorkspaceCacheError(f"{db}: cannot read the workspace table ({e})") from e
    finally:
        con.close()
    if row is None:
        return None
    radius, dof, classes, joints, digest = row
    if _digest(classes, joints) != digest:
        raise WorkspaceCacheError(f"{db}: model {key[:12]} fails its checksum (damaged file)")
    try:
        return WorkspaceModel(
            edge,
            int(radius),
            np.frombuffer(classes, dtype="<f4"),
            np.frombuffer(joints, dtype="<f4"),
            int(dof),
        )
    except ValueError as e:
        raise WorkspaceCacheError(f"{db}: model {key[:12]} is malformed ({e})") from e


def write_model(
    db: Path,
    key: str,
    arm: ArmFile,
    settings: BuildSettings,
    model: WorkspaceModel,
    stats: dict[str, float],
) -> None:
    """Stores the model under `key` in one transaction (replacing an older row)."""
    classes = np.asarray(model.classes, dtype="<f4").tobytes()
    joints = np.asarray(model.joints, dtype="<f4").tobytes()
    con = _connect(db)
    try:
        with con:
            con.execute(
                f"INSERT OR REPLACE INTO {TABLE} VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    arm.model.name,
                    arm.content_hash,
                    json.dumps(asdict(settings)),
                    model.radius,
                    model.dof,
                    classes,
                    joints,
                    _digest(classes, joints),
                    json.dumps(stats),
                    time.time(),
                ),
            )
    finally:
        con.close()


def _set_aside(db: Path) -> Path:
    """Moves a damaged cache file out of the way (kept for inspection) and returns its name."""
    aside = db.with_suffix(db.suffix + f".corrupt-{int(time.time())}")
    db.replace(aside)
    return aside


def build(
    arm: ArmFile, settings: BuildSettings, progress: Progress | None = None, threads: int = 0
) -> tuple[WorkspaceModel, dict[str, float]]:
    """Builds the model on all cores (no cache involved)."""
    builder = WorkspaceModelBuilder(arm.model, settings.parameters(threads))
    model = builder.build(progress)
    s = builder.stats
    stats = {
        "seconds": s.seconds,
        "ik_calls": s.ik_calls,
        "ik_problems": s.ik_problems,
        "targets": s.targets,
        "reachable": s.reachable,
    }
    return model, stats


def load_or_build(
    arm: ArmFile,
    db: Path | None = None,
    settings: BuildSettings | None = None,
    force: bool = False,
    progress: Progress | None = None,
) -> tuple[WorkspaceModel, BuildInfo]:
    """The model for this arm and settings: from the cache when valid, else built and stored."""
    settings = settings or BuildSettings()
    db = db or default_db_path()
    key = cache_key(arm, settings)
    reason = "forced rebuild" if force else "not in cache"
    if not force:
        try:
            cached = read_model(db, key, settings.edge)
        except WorkspaceCacheError as e:
            aside = _set_aside(db)
            reason = f"{e}; moved to {aside.name}, rebuilding"
            log.warning("%s", reason)
            cached = None
        if cached is not None:
            return cached, BuildInfo(key, False, "cached", 0.0, 0, 0, cached.reachable_entries)
    model, stats = build(arm, settings, progress)
    try:
        write_model(db, key, arm, settings, model, stats)
    except WorkspaceCacheError as e:
        aside = _set_aside(db)
        log.warning("%s; moved to %s, writing a new cache", e, aside.name)
        write_model(db, key, arm, settings, model, stats)
    return model, BuildInfo(
        key,
        True,
        reason,
        stats["seconds"],
        int(stats["ik_calls"]),
        int(stats["targets"]),
        model.reachable_entries,
    )
