"""Load a scenario file (docs/domain.md#files) into a `WorldState` plus goals, or refuse it.

Every problem raises `ScenarioError` naming the file, the entry (`modules[3] (M3)`,
`goal[0]`, `locks[2]`) and the field; nothing is returned half-loaded. Validation order:
shape of each entry, then cross-references (cells, anchor, locks), then the invariants of
the start state, then the goals. The arm file is found here too (`arm:`, see `_arm`), so a
loaded scenario names a file that exists.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from oos import data
from oos.executive.scenario.goals import Goal, goal_problems
from oos.executive.world.geometry import FACE_NAMES, Cell, face_index, rot_from_rpy
from oos.executive.world.invariants import check_invariants
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, RESERVED_IDS, ModuleSpec, Port, WorldState

_TOP_KEYS = {"name", "edge", "arm", "modules", "locks", "anchor", "servicer", "goal"}
_MODULE_KEYS = {"id", "cell", "orientation", "payload"}
_GOAL_KEYS = {"module", "cell", "orientation"}


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names file, entry and field."""


@dataclass
class Scenario:
    """A loaded scenario: the start `state`, the ordered `goals`, and file metadata; `arm`
    is the arm file, resolved (`_arm`)."""

    name: str
    path: str
    edge: float
    arm: Path
    state: WorldState
    goals: tuple[Goal, ...]


class _Ctx:
    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, entry: str, field: str, msg: str) -> ScenarioError:
        where = f"{entry}: {field}" if field else entry
        return ScenarioError(f"{self.path}: {where}: {msg}")


def read_yaml(path: str | Path, error: type[Exception]) -> Any:
    """The parsed YAML document at `path`; an `error` naming the file if it cannot be read
    or parsed (what every input file of oos goes through: scenarios, goals, fault scripts,
    link schedules)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise error(f"{path}: not valid YAML: {e}") from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate the YAML scenario at `path`."""
    return parse_scenario(read_yaml(path, ScenarioError), str(path))


def _cell(ctx: _Ctx, entry: str, field: str, v: Any) -> Cell:
    if (
        not isinstance(v, list)
        or len(v) != 3
        or any(isinstance(x, bool) or not isinstance(x, int) for x in v)
    ):
        raise ctx.fail(entry, field, f"expected a list of 3 integers, got {v!r}")
    return (v[0], v[1], v[2])


def _rot(ctx: _Ctx, entry: str, field: str, v: Any) -> int:
    if not isinstance(v, list):
        raise ctx.fail(entry, field, f"expected [roll, pitch, yaw] in degrees, got {v!r}")
    try:
        return rot_from_rpy(v)
    except ValueError as e:
        raise ctx.fail(entry, field, str(e)) from None


def _keys(ctx: _Ctx, entry: str, v: Any, allowed: set[str], required: set[str]) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise ctx.fail(entry, "", f"expected a mapping, got {type(v).__name__}")
    for k in sorted(map(str, v)):
        if k not in allowed:
            raise ctx.fail(entry, k, f"unknown field (allowed: {', '.join(sorted(allowed))})")
    for k in sorted(required):
        if k not in v:
            raise ctx.fail(entry, k, "missing")
    return v


def parse_scenario(doc: Any, path: str = "<scenario>") -> Scenario:
    """Validate an already-parsed YAML document. `path` is the file it came from: errors
    name it, and a relative `arm:` path is resolved against its folder."""
    ctx = _Ctx(path)
    top = _keys(ctx, "scenario", doc, _TOP_KEYS, {"name", "modules", "anchor", "servicer", "goal"})
    name = top["name"]
    if not isinstance(name, str) or not name:
        raise ctx.fail("scenario", "name", "expected a non-empty string")
    edge = top.get("edge", 0.40)
    if isinstance(edge, bool) or not isinstance(edge, int | float) or edge <= 0:
        raise ctx.fail("scenario", "edge", f"expected a positive length in metres, got {edge!r}")
    arm = _arm(ctx, top.get("arm"))
    specs, placements = _modules(ctx, top["modules"])
    anchor = top["anchor"]
    if not isinstance(anchor, str) or anchor not in specs:
        raise ctx.fail("scenario", "anchor", f"unknown module {anchor!r}")
    sv = _keys(ctx, "servicer", top["servicer"], {"cell", "offset", "orientation"}, {"cell"})
    try:
        pose = ServicerPose(
            _cell(ctx, "servicer", "cell", sv["cell"]),
            _cell(ctx, "servicer", "offset", sv.get("offset", [0, 0, 0])),
            sv.get("orientation", 0),
        )
    except (ValueError, TypeError) as e:
        if isinstance(e, ScenarioError):
            raise
        raise ctx.fail("servicer", "", str(e)) from None
    state = WorldState(specs, placements, [], anchor, pose, float(edge))
    locks = _locks(ctx, state, top.get("locks", "all"))
    state = WorldState(specs, placements, locks, anchor, pose, float(edge))
    problems = check_invariants(state)
    if problems:
        raise ctx.fail("scenario", "locks", "start state is not legal: " + "; ".join(problems))
    goals = _goals(ctx, specs, placements, top["goal"])
    for i, field, msg in goal_problems(state, goals):
        raise ctx.fail(f"goal[{i}] ({goals[i].module})", field, msg)
    return Scenario(name, path, float(edge), arm, state, goals)


def _arm(ctx: _Ctx, raw: Any) -> Path:
    """The arm file `arm:` names: a packaged arm by name (`lwr4`: a word without `/` and not
    ending in `.yaml`), else a path, relative to the scenario file's folder; the packaged
    default when absent. Never looked up in the working directory, so a scenario plans the
    same wherever it is run from."""
    if raw is None:
        return data.packaged_arm(data.DEFAULT_ARM)
    choices = f"packaged arms: {', '.join(data.arm_names())}"
    if not isinstance(raw, str) or not raw:
        raise ctx.fail(
            "scenario",
            "arm",
            f"expected a packaged arm name or an arm file, got {raw!r} ({choices})",
        )
    if "/" not in raw and not raw.endswith(".yaml"):
        if raw not in data.arm_names():
            raise ctx.fail("scenario", "arm", f"unknown arm {raw!r} ({choices}, or a file path)")
        return data.packaged_arm(raw)
    path = Path(raw)
    if not path.is_absolute():
        path = (Path(ctx.path).parent / path).resolve()
    if not path.is_file():
        raise ctx.fail("scenario", "arm", f"no such file {raw!r} ({path}; {choices})")
    return path


def _modules(ctx: _Ctx, raw: Any) -> tuple[dict[str, ModuleSpec], dict[str, tuple[Cell, int]]]:
    if not isinstance(raw, list) or not raw:
        raise ctx.fail("scenario", "modules", "expected a non-empty list")
    specs: dict[str, ModuleSpec] = {}
    placements: dict[str, tuple[Cell, int]] = {}
    where: dict[Cell, str] = {}
    for i, m in enumerate(raw):
        entry = f"modules[{i}]"
        m = _keys(ctx, entry, m, _MODULE_KEYS, {"id", "cell"})
        mid = m["id"]
        if not isinstance(mid, str) or not mid:
            raise ctx.fail(entry, "id", f"expected a non-empty string, got {mid!r}")
        entry = f"modules[{i}] ({mid})"
        if mid in RESERVED_IDS:
            raise ctx.fail(entry, "id", f"{mid!r} is reserved")
        if mid in specs:
            raise ctx.fail(entry, "id", "duplicate module id")
        cell = _cell(ctx, entry, "cell", m["cell"])
        if cell in where:
            raise ctx.fail(entry, "cell", f"cell {list(cell)} already holds {where[cell]}")
        rot = _rot(ctx, entry, "orientation", m.get("orientation", [0, 0, 0]))
        faces = [INTERFACE] * 6
        payload = m.get("payload", {})
        if not isinstance(payload, dict):
            raise ctx.fail(entry, "payload", "expected a mapping face -> payload name")
        for face in sorted(map(str, payload)):
            try:
                f = face_index(face)
            except ValueError as e:
                raise ctx.fail(entry, "payload", str(e)) from None
            kind = payload[face]
            if not isinstance(kind, str) or not kind or kind == INTERFACE:
                raise ctx.fail(entry, "payload", f"face {face}: expected a payload name")
            faces[f] = kind
        specs[mid] = ModuleSpec(mid, (faces[0], faces[1], faces[2], faces[3], faces[4], faces[5]))
        placements[mid] = (cell, rot)
        where[cell] = mid
    return specs, placements


def _port(ctx: _Ctx, state: WorldState, entry: str, v: Any) -> Port:
    if not isinstance(v, list) or len(v) != 2 or not all(isinstance(x, str) for x in v):
        raise ctx.fail(entry, "", f"expected [module, face], got {v!r}")
    if v[0] not in state.specs:
        raise ctx.fail(entry, "module", f"unknown module {v[0]!r}")
    if v[1] not in FACE_NAMES:
        raise ctx.fail(entry, "face", f"unknown face {v[1]!r}")
    if not state.specs[v[0]].is_interface(FACE_NAMES.index(v[1])):
        raise ctx.fail(entry, "face", f"{v[0]} {v[1]} is a payload, it cannot lock")
    return (v[0], v[1])


def _locks(ctx: _Ctx, state: WorldState, raw: Any) -> list[tuple[Port, Port]]:
    if raw == "all":
        return [
            pair for m in state.specs for pair in state.touching_interfaces(m) if pair[0] < pair[1]
        ]
    if not isinstance(raw, list):
        raise ctx.fail("scenario", "locks", "expected 'all' or a list of [[M, face], [M, face]]")
    out: list[tuple[Port, Port]] = []
    used: dict[Port, int] = {}
    for i, pair in enumerate(raw):
        entry = f"locks[{i}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise ctx.fail(entry, "", f"expected [[M, face], [M, face]], got {pair!r}")
        a = _port(ctx, state, entry, pair[0])
        b = _port(ctx, state, entry, pair[1])
        if (a, b) not in state.touching_interfaces(a[0]):
            raise ctx.fail(entry, "", f"faces {list(a)} and {list(b)} do not touch")
        for p in (a, b):
            if p in used:
                raise ctx.fail(entry, "", f"{list(p)} is already locked in locks[{used[p]}]")
            used[p] = i
        out.append((a, b))
    return out


def _goals(
    ctx: _Ctx,
    specs: dict[str, ModuleSpec],
    placements: dict[str, tuple[Cell, int]],
    raw: Any,
) -> tuple[Goal, ...]:
    """Goal entries in file order; a missing orientation keeps the module's current one."""
    if not isinstance(raw, list):
        raise ctx.fail("scenario", "goal", "expected a list of placements")
    out: list[Goal] = []
    for i, g in enumerate(raw):
        entry = f"goal[{i}]"
        g = _keys(ctx, entry, g, _GOAL_KEYS, {"module", "cell"})
        mid = g["module"]
        if not isinstance(mid, str) or mid not in specs:
            raise ctx.fail(entry, "module", f"unknown module {mid!r}")
        entry = f"goal[{i}] ({mid})"
        cell = _cell(ctx, entry, "cell", g["cell"])
        rot = placements[mid][1]
        if "orientation" in g:
            rot = _rot(ctx, entry, "orientation", g["orientation"])
        out.append(Goal(mid, cell, rot))
    return tuple(out)
