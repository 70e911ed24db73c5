"""The real kinematics of a scenario: its arm file, and the workspace model for its edge.

The factory the command line, the executive and the simulated arm call to turn a scenario
into an `ArmKinematics`. The scenario loader has already resolved the arm file
(`Scenario.arm`: a packaged arm by name, or a path relative to the scenario's folder).
"""

from __future__ import annotations

from pathlib import Path

from oos import kin_core
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.scenario.loader import Scenario
from oos.kin_core import workspace


def kinematics_for(scenario: Scenario, db: Path | None = None) -> ArmKinematics:
    """The real kinematics of a scenario: its arm, and the workspace model for its cell edge
    from the cache (`db`, default $OOS_CACHE_DIR), built on first use."""
    arm = kin_core.load_arm(scenario.arm)
    settings = workspace.BuildSettings(edge=scenario.edge)
    model, _ = workspace.load_or_build(arm, db or workspace.default_db_path(), settings)
    return ArmKinematics(arm, model)
