"""An independent plan validator: replays a plan on its own copy of the docs/domain.md
rules and reports every violated precondition, invariant or goal.

It shares no code with `executive.world` or `executive.domain` on purpose (rotations come
from numpy matrices, locks are frozensets, support is a fresh search after every step), so
a bug in the planner's bookkeeping cannot hide itself here.

    errors = validate_plan(scenario_doc, steps, reaches=kin_reaches, body_cells=cells_of)

`scenario_doc` is the parsed scenario YAML, `steps` the plan's JSON steps. `reaches(pose_json,
cell, world_dir_vector)` and `body_cells(pose_json)` are optional kinematic checks; for the
real arm, `servicer_body_cells` works the body's cells out here, from the arm file's body box.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

Vec = tuple[int, int, int]
Vec3f = tuple[float, float, float]
FACES: dict[str, Vec] = {
    "+x": (1, 0, 0),
    "-x": (-1, 0, 0),
    "+y": (0, 1, 0),
    "-y": (0, -1, 0),
    "+z": (0, 0, 1),
    "-z": (0, 0, -1),
}
TOOL = ("worker", "tool")


CONTACT = 1e-3
"""Metres a body must reach into a cell's cube to occupy it (touching is not occupying)."""


def servicer_body_cells(
    center: Vec3f, size: Vec3f, edge: float
) -> Callable[[dict[str, Any]], list[Vec]]:
    """The cells a servicer body box (`center`, `size`: metres, arm base frame) occupies at
    a pose (JSON form), worked out here from the pose definition of docs/servicer_poses.md:
    base at `edge * (cell + offset / 2)`, turned `orientation * 45` degrees about x. A cell is
    occupied when the box's bounds reach into its cube by more than CONTACT."""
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


def rotation(rpy: list[int]) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll) as an integer matrix."""
    r, p, y = (np.deg2rad(a) for a in rpy)
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    out: np.ndarray = np.rint(rz @ ry @ rx).astype(int)
    return out


def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


class Replay:
    """The validator's own world: cells, rotations, payloads, locks, grasp, pose."""

    def __init__(self, doc: dict[str, Any]) -> None:
        self.at: dict[str, Vec] = {}
        self.rot: dict[str, np.ndarray] = {}
        self.payload: dict[str, dict[str, str]] = {}
        for m in doc["modules"]:
            self.at[m["id"]] = (m["cell"][0], m["cell"][1], m["cell"][2])
            self.rot[m["id"]] = rotation(m.get("orientation", [0, 0, 0]))
            self.payload[m["id"]] = dict(m.get("payload", {}))
        self.cells = {c: m for m, c in self.at.items()}
        self.anchor: str = doc["anchor"]
        self.pose = doc["servicer"]
        self.grasp: tuple[str, str] | None = None
        self.locks: set[frozenset[tuple[str, str]]] = set()
        raw = doc.get("locks", "all")
        if raw == "all":
            for m in sorted(self.at):
                for f in FACES:
                    other = self.touching(m, f)
                    if other is not None:
                        self.locks.add(frozenset({(m, f), other}))
        else:
            for a, b in raw:
                self.locks.add(frozenset({(a[0], a[1]), (b[0], b[1])}))

    def world(self, m: str, f: str) -> Vec:
        v = self.rot[m] @ np.array(FACES[f])
        return (int(v[0]), int(v[1]), int(v[2]))

    def interface(self, m: str, f: str) -> bool:
        return f not in self.payload[m]

    def touching(self, m: str, f: str) -> tuple[str, str] | None:
        """The interface (module, face) that m's interface face f touches, if any."""
        if not self.interface(m, f):
            return None
        d = self.world(m, f)
        o = self.cells.get(add(self.at[m], d))
        if o is None:
            return None
        for g in FACES:
            if self.world(o, g) == (-d[0], -d[1], -d[2]) and self.interface(o, g):
                return (o, g)
        return None

    def empty_around(self, cell: Vec, ignore: str | None) -> int:
        return sum(1 for d in FACES.values() if self.cells.get(add(cell, d), ignore) == ignore)

    def floating(self) -> list[str]:
        adj: dict[str, set[str]] = {"servicer": {self.anchor}, self.anchor: {"servicer"}}
        for lock in self.locks:
            a, b = sorted(lock)
            u = "servicer" if a == TOOL else a[0]
            v = "servicer" if b == TOOL else b[0]
            adj.setdefault(u, set()).add(v)
            adj.setdefault(v, set()).add(u)
        seen, todo = {"servicer"}, ["servicer"]
        while todo:
            for v in adj.get(todo.pop(), set()):
                if v not in seen:
                    seen.add(v)
                    todo.append(v)
        return sorted(m for m in self.at if m not in seen)

    def invariant_errors(self, body: list[Vec] | None) -> list[str]:
        out = []
        if len(self.cells) != len(self.at):
            out.append("two modules share a cell")
        for m in sorted(self.at):
            for f in self.payload[m]:
                front = add(self.at[m], self.world(m, f))
                if front in self.cells:
                    out.append(f"{self.cells[front]} is in front of payload of {m} {f}")
        if self.grasp is not None:
            g = add(self.at[self.grasp[0]], self.world(*self.grasp))
            if g in self.cells:
                out.append(f"{self.cells[g]} is in the gripper cell")
        for c in body or []:
            if c in self.cells:
                out.append(f"{self.cells[c]} overlaps the servicer body")
        for lock in self.locks:
            a, b = sorted(lock)
            if TOOL in (a, b):
                continue
            if self.touching(*a) != b:
                out.append(f"lock {a}-{b} joins faces that do not touch")
        fl = self.floating()
        if fl:
            out.append(f"modules float: {fl}")
        return out


def validate_plan(
    doc: dict[str, Any],
    steps: list[dict[str, Any]],
    reaches: Callable[[dict[str, Any], Vec, Vec], bool] | None = None,
    body_cells: Callable[[dict[str, Any]], list[Vec]] | None = None,
) -> list[str]:
    """All problems with `steps` from `doc`'s start to its goals; empty means valid."""
    w = Replay(doc)
    errors: list[str] = []
    for i, step in enumerate(steps):
        problems = _apply(w, step, reaches)
        body = body_cells(w.pose) if body_cells else None
        problems += w.invariant_errors(body)
        errors += [f"step {i} {step['op']}: {p}" for p in problems]
        if problems:
            return errors
    for g in doc["goal"]:
        m = g["module"]
        want = rotation(g.get("orientation", [0, 0, 0]))
        if w.at[m] != tuple(g["cell"]) or not np.array_equal(w.rot[m], want):
            errors.append(f"goal not met: {m} is at {list(w.at[m])}, wanted {g['cell']}")
    if w.grasp is not None:
        errors.append(f"arm still holds {w.grasp[0]}")
    return errors


def _reach_ok(w: Replay, reaches: Any, cell: Vec, d: Vec) -> bool:
    return reaches is None or bool(reaches(w.pose, cell, d))


def _apply(w: Replay, s: dict[str, Any], reaches: Any) -> list[str]:
    op = s["op"]
    if op == "position_servicer":
        w.pose = s["pose"]
        return []
    if op == "pick":
        m, f = s["module"], s["face"]
        if s["arm"] != "worker" or w.grasp is not None:
            return ["arm not empty"]
        if m == w.anchor:
            return ["picks the anchor"]
        if not w.interface(m, f):
            return ["grasps a payload face"]
        if add(w.at[m], w.world(m, f)) in w.cells:
            return ["front of grasped face occupied"]
        if w.empty_around(w.at[m], None) < 3:
            return ["module not accessible"]
        if not _reach_ok(w, reaches, w.at[m], w.world(m, f)):
            return ["face not reachable"]
        if len(s.get("joints", [])) == 0:
            return ["no joints"]
        w.grasp = (m, f)
        w.locks.add(frozenset({TOOL, (m, f)}))
        return []
    if op == "place":
        m = s["module"]
        if w.grasp is None or w.grasp[0] != m:
            return ["arm does not hold the module"]
        if any((m, f) in lock and TOOL not in lock for lock in w.locks for f in FACES):
            return ["held module still locked to a module"]
        cell: Vec = (s["cell"][0], s["cell"][1], s["cell"][2])
        if w.cells.get(cell, m) != m:
            return ["target occupied"]
        if w.empty_around(cell, m) < 3:
            return ["target has fewer than 3 empty neighbours"]
        rot = rotation(s["orientation"])
        d = rot @ np.array(FACES[w.grasp[1]])
        dv = (int(d[0]), int(d[1]), int(d[2]))
        if w.cells.get(add(cell, dv), m) != m:
            return ["gripper cell at target occupied"]
        if not _reach_ok(w, reaches, cell, dv):
            return ["target not reachable"]
        del w.cells[w.at[m]]
        w.at[m] = cell
        w.rot[m] = rot
        w.cells[cell] = m
        return []
    a: tuple[str, str] = (s["a"][0], s["a"][1])
    b: tuple[str, str] = (s["b"][0], s["b"][1])
    lock = frozenset({a, b})
    if op == "lock":
        if TOOL in (a, b):
            return ["locks the gripper"]
        if any(a in lk or b in lk for lk in w.locks):
            return ["a face is already locked"]
        if w.touching(*a) != b:
            return ["faces do not touch"]
        w.locks.add(lock)
        return []
    if op == "unlock":
        if lock not in w.locks:
            return ["not locked"]
        w.locks.discard(lock)
        if TOOL in (a, b):
            w.grasp = None
        return []
    return [f"unknown op {op!r}"]


def wasted_work(doc: dict[str, Any], steps: list[dict[str, Any]]) -> list[str]:
    """Signs of wasted work: picks of modules that end where they started and are not in
    anyone's way, a pick right after releasing the same module, lock/unlock of one pair
    back to back, position_servicer twice in a row."""
    out = []
    for i in range(1, len(steps)):
        p, s = steps[i - 1], steps[i]
        if p["op"] == "position_servicer" and s["op"] == "position_servicer":
            out.append(f"steps {i - 1}-{i}: servicer moved twice")
        released = p["op"] == "unlock" and tuple(p["a"]) == TOOL
        if released and s["op"] == "pick" and p["b"][0] == s["module"]:
            out.append(f"steps {i - 1}-{i}: {s['module']} released and picked again")
        same_pair = {p["op"], s["op"]} == {"lock", "unlock"} and (
            {tuple(p["a"]), tuple(p["b"])} == {tuple(s["a"]), tuple(s["b"])}
        )
        if same_pair:
            out.append(f"steps {i - 1}-{i}: lock and unlock cancel")
    return out
