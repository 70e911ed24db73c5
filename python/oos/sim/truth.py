"""The ground truth the arm stub keeps: the real world, judged by the independent oracle.

Why the stub judges every step with `oos.sim.oracle` (and the real kinematics through
oos.kin_core) instead of the executive's rules: a plan the executive believes in must
still be refused when the true world or the rules of docs/domain.md disagree, so that a
wrong model *or a wrong rule in the executive* shows up as INFEASIBLE naming the broken
precondition, instead of as a corrupted world. Injected faults are checked first, because
a jammed lock or a slipping face is something the rules cannot know.

All methods take the one lock: the worker thread executes while the Zenoh handler threads
answer `state` queries.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec
import numpy as np

from oos import msgs
from oos.msgs.plan import describe_step
from oos.sim import oracle
from oos.sim.faults import FaultPlan, lock_key
from oos.sim.motion import ArmMotion


@dataclass(frozen=True)
class Outcome:
    """How an executed step ended: `code` OK, or why not (with the fault when known)."""

    code: msgs.ReplyCode
    message: str = ""
    fault: msgs.Fault | None = None

    @property
    def ok(self) -> bool:
        """True when the step was applied to the ground truth."""
        return self.code == msgs.ReplyCode.OK


class GroundTruth:
    """The true world plus the arm's joints, the faults that showed, and an audit trail."""

    def __init__(self, world: oracle.World, kin: oracle.Kinematics, faults: FaultPlan) -> None:
        self.world = world
        self.kin = kin
        self.faults = faults
        self.joints: tuple[float, ...] = ()
        self.motion = ArmMotion.of(kin)  # the arm follows each step's path (sim.motion)
        self.known_faults: list[msgs.Fault] = []
        self.executed: list[str] = []
        self.violations: list[str] = []
        self.lock = threading.Lock()

    @classmethod
    def from_scenario(cls, path: str | Path, faults: FaultPlan) -> GroundTruth:
        """The start state of a scenario file, with the real kinematics of its arm.
        Raises oracle.ScenarioDocError (a ValueError naming the file) when the file cannot
        be read or its start state breaks an invariant."""
        where = str(path)
        doc = oracle.read_scenario(path)
        world = oracle.World(doc, where)
        kin = oracle.ArmChecks.for_arm(oracle.arm_of(doc, where), oracle.edge_of(doc, where))
        problems = oracle.invariant_errors(world, kin.body_cells(world.pose))
        if problems:
            raise oracle.ScenarioDocError(f"{where}: start state: {'; '.join(problems)}")
        return cls(world, kin, faults)

    def check(self, step: msgs.Step) -> str | None:
        """Why `step` is impossible in the true world now, or None; changes nothing."""
        with self.lock:  # (the kinematics serve one thread at a time)
            trial = self.world.copy()
            return oracle.apply_step(trial, oracle.step_dict(step), self.kin).reason

    def execute(self, command_id: str, step: msgs.Step) -> Outcome:
        """Applies `step` to the truth unless a fault or the rules stop it; then audits."""
        with self.lock:
            fault = self._fault_for(step)
            if fault is not None:
                if fault not in self.known_faults:
                    self.known_faults.append(fault)
                return Outcome(msgs.ReplyCode.EXECUTION_ERROR, _fault_text(fault), fault)
            if self.motion is not None:  # the arm's motion, checked in the true world
                refused = self.motion.refuses(self.world, step, lambda: self._rules(step))
                if refused is not None:
                    return Outcome(msgs.ReplyCode.EXECUTION_ERROR, refused.message, refused.fault)
            verdict = oracle.apply_step(self.world, oracle.step_dict(step), self.kin)
            if verdict.reason is not None:
                return Outcome(msgs.ReplyCode.INFEASIBLE, verdict.reason)
            if isinstance(step, msgs.Pick | msgs.Place) and verdict.joints:
                self.joints = verdict.joints
            if self.motion is not None:
                self.joints = self.motion.joints_now()
            self.executed.append(command_id)
            problems = oracle.invariant_errors(self.world, self.kin.body_cells(self.world.pose))
            what = f"after {command_id} ({describe_step(step)})"
            self.violations += [f"{what}: {p}" for p in problems]
            return Outcome(msgs.ReplyCode.OK)

    def _rules(self, step: msgs.Step) -> str | None:
        """Why the rules refuse `step` now (on a copy of the world), or None."""
        return oracle.apply_step(self.world.copy(), oracle.step_dict(step), self.kin).reason

    def _fault_for(self, step: msgs.Step) -> msgs.Fault | None:
        if (
            isinstance(step, msgs.Pick)
            and (step.module, step.face) in self.faults.ungraspable_faces
        ):
            return msgs.UngraspableFace(face=(step.module, step.face))
        if isinstance(step, msgs.Unlock):
            a, b = (step.a[0], step.a[1]), (step.b[0], step.b[1])
            if lock_key(a, b) in self.faults.jammed_locks:
                return msgs.JammedLock(a=a, b=b)
        return None

    def arm_state(self) -> msgs.ArmState:
        """The arm's joints and the face its gripper holds."""
        with self.lock:
            return self._arm_state()

    def _arm_state(self) -> msgs.ArmState:
        return msgs.ArmState(joints=self.joints, grasped=self.world.grasp)

    def snapshot(self) -> tuple[msgs.ArmState, msgs.WorldSnapshot]:
        """Arm state and world snapshot (with the faults that showed) from one instant."""
        with self.lock:
            return self._arm_state(), oracle.world_snapshot(self.world, self.known_faults)

    def report(self) -> dict[str, Any]:
        """The JSON summary `--report` writes: executed ids in order, invariant violations,
        the faults that showed, and the final world."""
        arm, world = self.snapshot()
        with self.lock:
            return {
                "schema": "oos.sim.report/1",
                "executed": list(self.executed),
                "violations": list(self.violations),
                "faults": msgspec.to_builtins(self.known_faults),
                "arm": msgspec.to_builtins(arm),
                "world": msgspec.to_builtins(world),
            }

    def memory(self) -> dict[str, Any]:
        """What the truth must keep across a restart of the arm node (`recall` takes it)."""
        data = self.report()
        data["joints"] = list(self.joints)
        return data

    def recall(self, saved: dict[str, Any]) -> None:
        """Take back `memory()`: the world, the joints, the faults shown, the audit trail.
        Raises ValueError when the saved world names other modules than this one."""
        snap = msgspec.convert(saved["world"], msgs.WorldSnapshot)
        faults = msgspec.convert(saved["faults"], list[msgs.Fault])
        with self.lock:
            self.world = oracle.world_from_snapshot(self.world, snap)
            self.joints = tuple(float(q) for q in saved["joints"])
            if self.motion is not None and len(self.joints) == self.motion.arm.dof:
                self.motion.joints, self.motion.grasp = np.array(self.joints), None
            self.known_faults = faults
            self.executed = [str(x) for x in saved["executed"]]
            self.violations = [str(x) for x in saved["violations"]]


def _fault_text(fault: msgs.Fault) -> str:
    if isinstance(fault, msgs.MotionCollision):
        return f"the arm's motion collides: {fault.part} hits {fault.obstacle}"
    if isinstance(fault, msgs.JammedLock):
        return (
            f"lock {fault.a[0]} {fault.a[1]} / {fault.b[0]} {fault.b[1]} is jammed: it did not open"
        )
    return f"face {fault.face[0]} {fault.face[1]} could not be grasped"
