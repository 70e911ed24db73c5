"""`oos.sim.oracle`: the rules of docs/domain.md written a second time, apart from the executive.

The one independent judge of plans and steps: the arm stub applies every command to its
ground truth through it (`apply_step`, then `invariant_errors`), and the tests and the
benchmarks check every plan with it (`validate_plan`). It shares no code with the
executive on purpose, so a wrong rule in the executive shows up as a refused step
instead of being agreed on by both sides (README.md, "The oracle").

Modules: `geometry` (faces, rotations), `world` (the world kept), `operators` (the five
operators), `invariants`, `plans` (whole plans, goals), `checks` and `arm` (the kinematic
questions; the real arm through oos.kin_core), `scenario` (reading files), `wire`
(oos.msgs messages).
"""

from oos.sim.oracle.arm import ArmChecks
from oos.sim.oracle.checks import Callables, Joints, Kinematics
from oos.sim.oracle.geometry import FACES, TOOL, Port, Vec, add, canonical_rpy, rotation
from oos.sim.oracle.invariants import invariant_errors
from oos.sim.oracle.operators import Verdict, apply_step
from oos.sim.oracle.plans import goal_errors, validate_plan, wasted_work
from oos.sim.oracle.scenario import arm_of, edge_of, read_scenario, read_yaml
from oos.sim.oracle.shapes import servicer_body_cells
from oos.sim.oracle.wire import op_name, step_dict, world_from_snapshot, world_snapshot
from oos.sim.oracle.world import ScenarioDocError, World

__all__ = [
    "FACES",
    "TOOL",
    "ArmChecks",
    "Callables",
    "Joints",
    "Kinematics",
    "Port",
    "ScenarioDocError",
    "Vec",
    "Verdict",
    "World",
    "add",
    "apply_step",
    "arm_of",
    "canonical_rpy",
    "edge_of",
    "goal_errors",
    "invariant_errors",
    "op_name",
    "read_scenario",
    "read_yaml",
    "rotation",
    "servicer_body_cells",
    "step_dict",
    "validate_plan",
    "wasted_work",
    "world_from_snapshot",
    "world_snapshot",
]
