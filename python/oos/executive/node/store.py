"""Persistence of the executive (SQLite): goal, plan, progress and world model, so that a
killed and restarted executive resumes without repeating or skipping an operator.

One row, written in one transaction after every decision; the command in flight is part of
it, and a restart resends that command with the same id (the arm answers REPLAYED when it
has already run it).
"""

from __future__ import annotations

import dataclasses
import json
import sqlite3
from pathlib import Path
from typing import Any

import msgspec

from oos import msgs
from oos.executive.node.core import ExecutiveCore, Progress
from oos.executive.world.snapshot import state_from_snapshot, world_snapshot

_SCHEMA = """
CREATE TABLE IF NOT EXISTS executive (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    progress TEXT NOT NULL,
    world BLOB NOT NULL,
    faults BLOB NOT NULL,
    seq INTEGER NOT NULL
)
"""


class ExecutiveStore:
    """The executive's persistent state in one SQLite file."""

    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._con = sqlite3.connect(path)
        self._con.execute("PRAGMA journal_mode=WAL")
        self._con.execute("PRAGMA synchronous=NORMAL")
        self._con.execute(_SCHEMA)

    def close(self) -> None:
        self._con.close()

    def save(self, core: ExecutiveCore) -> None:
        """Writes the core's goal, plan, progress, world model and faults atomically."""
        progress = json.dumps(dataclasses.asdict(core.progress), sort_keys=True)
        world = msgspec.json.encode(world_snapshot(core.model))
        faults = msgspec.json.encode(core.faults.messages())
        with self._con:
            self._con.execute(
                "INSERT OR REPLACE INTO executive VALUES (1, ?, ?, ?, ?)",
                (progress, world, faults, core.seq),
            )

    def load(self, core: ExecutiveCore) -> bool:
        """Restores a saved state into `core`; False when there is none."""
        row = self._con.execute("SELECT progress, world, faults, seq FROM executive").fetchone()
        if row is None:
            return False
        progress, world, faults, seq = row
        raw: dict[str, Any] = json.loads(progress)
        core.progress = Progress(**raw)
        snap = msgspec.json.decode(world, type=msgs.WorldSnapshot)
        core.model = state_from_snapshot(core.model, snap)
        for f in msgspec.json.decode(faults, type=tuple[msgs.Fault, ...]):
            core.faults.record(f, core.model)
        core.seq = int(seq)
        return True
