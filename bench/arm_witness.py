"""Is a random task feasible with the real arm? Witnesses and counts for bench/random_tasks.py.

The random tasks' goals come from walks of moves legal by the symbolic rules. Whether the
real arm can make those moves is a separate question, answered here with the planner's own
operators (`domain.operators.Operators`) and `ArmKinematics`:

- `walk_witness` replays the walk: for each move, a grasp face free at both ends, the
  first servicer pose of the workspace model's inverse query (`poses_reaching`, in its
  rating order) where the body fits and IK + collision confirm the pick, then the first
  such pose that lets the place succeed. If every move has them, the walk is a plan with
  the real arm (checked again by the independent validator): the task is feasible. If a
  move has none, the note names it with the counts (poses the model proposes / where the
  body fits / that confirm). No witness does not prove a task infeasible: another order,
  another face after a regrasp, or moving other modules first may work.
- `goal_surroundings` asks, for each goal, how many poses reach a free face of its module
  in the walk's end state.
- `ArmWalk` is a generator hook (`random_clients.add_goals(admit=...)`): it admits a move
  only if the real arm can make it in the walk's current state, so a walk made with it is
  a witness by construction.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from itertools import product
from typing import Any

from exec_helpers import arm_validator_kinematics
from random_clients import Move, RandomTask

from oos import kin_core
from oos.executive.domain import planner
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.domain.operators import Operators
from oos.executive.htn import Failure, Step
from oos.executive.scenario.loader import parse_scenario
from oos.executive.world.geometry import FACE_NAMES, Cell, neighbour
from oos.executive.world.pose import ServicerPose
from oos.executive.world.state import INTERFACE, WORKER_TOOL, WorldState
from oos.msgs import WORKER_ARM
from oos.sim.oracle import validate_plan


@dataclass
class PoseScan:
    """The poses of the model's inverse query for one target that fit and confirm, made
    lazily; what was looked at so far is counted."""

    kin: ArmKinematics
    state: WorldState
    cell: Cell
    face: int
    held: str | None
    proposed: int = 0
    fits: int = 0
    confirmed: int = 0

    def __iter__(self) -> Iterator[ServicerPose]:
        poses = self.kin.poses_reaching([(self.cell, self.face)])
        self.proposed = len(poses)
        for p in poses:
            if not self.kin.servicer_fits(self.state, p):
                continue
            self.fits += 1
            if self.kin.confirm(self.state, p, self.cell, self.face, self.held) is not None:
                self.confirmed += 1
                yield p

    def count(self) -> PoseScan:
        """Scan them all (for the counts)."""
        for _ in self:
            pass
        return self

    def text(self, what: str) -> str:
        return (
            f"{what} face {FACE_NAMES[self.face]} at {list(self.cell)}: {self.proposed} model "
            f"poses, {self.fits} fit, {self.confirmed} confirm"
        )


def grasp_faces(state: WorldState, m: str, target: Cell) -> list[int]:
    """m's interface faces (local) with an empty front here and at `target` (m keeps its
    turn, so a face points the same way at both)."""
    out = []
    for local in range(6):
        if state.specs[m].faces[local] != INTERFACE:
            continue
        w = state.world_dir(m, local)
        fronts = (neighbour(state.cell_of[m], w), neighbour(target, w))
        if all(state.occupant.get(c, m) == m for c in fronts):
            out.append(local)
    return out


class ArmMoves:
    """Moves made with the planner's operators and the real kinematics on one state; the
    steps so far."""

    def __init__(self, kin: ArmKinematics, state: WorldState) -> None:
        self.kin = kin
        self.state = state
        self.ops = Operators(kin)
        self.plan: list[Step] = []

    def _apply(self, task: tuple[Any, ...]) -> bool:
        got = getattr(self.ops, task[0])(self.state, *task[1:])
        if isinstance(got, Failure):
            return False
        self.plan.append(Step(task, got.data))
        return True

    def _undo(self, mark: int, size: int) -> None:
        self.state.undo_to(mark)
        del self.plan[size:]

    def move(self, m: str, target: Cell) -> str | None:
        """Make the move (None), or leave the state as it was and say why not."""
        state = self.state
        rot = state.rot_of[m]
        notes = []
        for local in grasp_faces(state, m, target):
            w, face = state.world_dir(m, local), FACE_NAMES[local]
            mark, size = state.mark(), len(self.plan)
            pick = PoseScan(self.kin, state, state.cell_of[m], w, None)
            for p in pick:
                if self._apply(("position_servicer", p)) and self._apply(
                    ("pick", WORKER_ARM, m, face)
                ):
                    break
                self._undo(mark, size)
            else:
                notes.append(pick.text("pick"))
                continue
            if not all(self._apply(("unlock", a, b)) for a, b in state.module_locks(m)):
                notes.append(f"{m}'s locks cannot all be opened")
                self._undo(mark, size)
                continue
            picked = state.mark(), len(self.plan)
            place = PoseScan(self.kin, state, target, w, m)
            for p in place:
                if (
                    self._apply(("position_servicer", p))
                    and self._apply(("place", WORKER_ARM, m, target, rot))
                    and all(self._apply(("lock", a, b)) for a, b in state.touching_interfaces(m))
                    and self._apply(("unlock", WORKER_TOOL, (m, face)))
                ):
                    return None
                self._undo(*picked)
            where = f"{FACE_NAMES[w]} at {list(pick.cell)}"
            notes.append(f"pick face {where} ok, then " + place.text("place"))
            self._undo(mark, size)
        return "; ".join(notes) or "no grasp face free at both ends"

    def detour(self, m: str, target: Cell, avoid: set[Cell], tries: int) -> Cell | None:
        """Move m to `target` by way of a temporary cell, where it is put down and picked
        again, perhaps by another face (a regrasp); the temporary cell (the nearest of the
        `tries` nearest to the target, none in `avoid`, that works), or None."""
        state = self.state
        src = state.cell_of[m]
        near: set[Cell] = set()
        for c in (src, target):
            for d in product(range(-2, 3), repeat=3):
                near.add((c[0] + d[0], c[1] + d[1], c[2] + d[2]))
        cells = sorted(
            (c for c in near - avoid if c not in state.occupant and c != target and
             any(state.occupant.get(neighbour(c, f), m) != m for f in range(6))),
            key=lambda c: (sum(abs(a - b) for a, b in zip(c, target, strict=True)), c),
        )  # fmt: skip
        for c in cells[:tries]:
            mark, size = state.mark(), len(self.plan)
            if self.move(m, c) is None and self.move(m, target) is None:
                return c
            self._undo(mark, size)
        return None


@dataclass
class Witness:
    """A walk replayed with the real arm: `ok` if every move was made (and the plan is
    valid), else `note` says which move failed and why."""

    ok: bool
    note: str
    steps: list[dict[str, Any]] = field(default_factory=list)


def walk_witness(
    task: RandomTask,
    kin: ArmKinematics,
    arm: kin_core.ArmFile,
    validate: bool = True,
    detours: int = 0,
) -> Witness:
    """Replay the task's walk with the real arm (module doc); a move the arm cannot make
    as it stands may go by way of one of the `detours` temporary cells nearest its target
    (`ArmMoves.detour`). With `validate`, the plan made is checked by the independent
    validator too (slow on large clients)."""
    arm_moves = ArmMoves(kin, parse_scenario(task.doc, "<walk>").state)
    avoid = {tuple(g["cell"]) for g in task.doc["goal"]}
    detoured = []
    for i, (m, target, _face) in enumerate(task.walk):
        src = arm_moves.state.cell_of[m]
        why = arm_moves.move(m, target)
        if why is not None and detours:
            via = arm_moves.detour(m, target, avoid, detours)
            if via is not None:
                detoured.append(f"move {i} ({m}) by way of {list(via)}")
                why = None
            else:
                why += f"; no detour by the {detours} cells nearest the target"
        if why is not None:
            return Witness(False, f"move {i} ({m} {list(src)} -> {list(target)}): {why}")
    steps = planner.steps_json(arm_moves.plan)
    errors = (
        validate_plan(task.doc, steps, **arm_validator_kinematics(kin, arm)) if validate else []
    )
    if errors:
        return Witness(False, f"the arm walk fails the validator: {errors[:2]}", steps)
    picks = sum(1 for s in steps if s["op"] == "pick")
    how = f" ({', '.join(detoured)})" if detoured else ""
    checked = ", valid" if validate else ""
    return Witness(True, f"{len(steps)} steps, {picks} picks{checked}{how}", steps)


DETOURS = 250
"""Temporary cells a witness tries for a move the arm cannot make as it stands."""


def feasibility(
    task: RandomTask,
    kin: Callable[[], ArmKinematics],
    arm: kin_core.ArmFile,
    validate: bool = False,
) -> str:
    """Whether the task's walk is a plan with the real arm: "yes: ...", "yes, with a
    detour: ..." (some move by way of a temporary cell, a regrasp), or "no: ..." with the
    move the arm cannot make and why (`walk_witness`)."""
    w = walk_witness(task, kin(), arm, validate)
    if w.ok:
        return "yes: " + w.note
    d = walk_witness(task, kin(), arm, validate, detours=DETOURS)
    if d.ok:
        return f"yes, with a detour: {d.note}; as walked: {w.note}"
    return "no: " + w.note


def goal_surroundings(task: RandomTask, kin: ArmKinematics) -> list[str]:
    """For each goal: the poses reaching each free face of its module in the walk's end
    state (the goal's final surroundings), as counts."""
    final = {g["module"]: g["cell"] for g in task.doc["goal"]}
    modules = [{**m, "cell": final.get(m["id"], m["cell"])} for m in task.doc["modules"]]
    try:
        state = parse_scenario({**task.doc, "goal": [], "modules": modules}, "<goals>").state
    except ValueError as e:  # the servicer's start pose may overlap the goal state
        return [f"goal surroundings not checked: {e}"]
    lines = []
    for g in task.doc["goal"]:
        m = g["module"]
        cell = state.cell_of[m]
        scans = [
            PoseScan(kin, state, cell, state.world_dir(m, f), m).count()
            for f in grasp_faces(state, m, cell)
        ]
        ok = sum(s.confirmed for s in scans)
        detail = ", ".join(
            f"{FACE_NAMES[s.face]} {s.confirmed}/{s.fits}/{s.proposed}" for s in scans
        )
        lines.append(
            f"goal {m} at {list(cell)}: {ok} poses confirm over its free faces "
            f"(per face confirm/fit/model: {detail or 'no free face'})"
        )
    return lines


class ArmWalk:
    """`add_goals`' admit hook: a move is admitted only if the real arm makes it in the
    walk's current state (which then advances by it)."""

    def __init__(self, kin: ArmKinematics, doc: dict[str, Any]) -> None:
        self.arm = ArmMoves(kin, parse_scenario({**doc, "goal": []}, "<walk>").state)
        self.cannot_pick: set[str] = set()  # modules with no pick at this walk step
        self.step = 0

    def __call__(self, move: Move, walked: int) -> bool:
        if walked != self.step:
            self.cannot_pick.clear()
            self.step = walked
        if move.module in self.cannot_pick:
            return False
        why = self.arm.move(move.module, move.cell)
        if why is not None and "pick" in why and " ok, then " not in why:
            self.cannot_pick.add(move.module)
        return why is None
