"""The real kinematics of a scenario: its arm file, and the workspace model for its edge.

The factory the command line, the executive and the simulated arm call to turn a scenario
into an `ArmKinematics`; the arm file is resolved here, in one place.
"""

from __future__ import annotations

from pathlib import Path

from oos import kin_core
from oos.data import DEFAULT_ARM as DEFAULT_ARM_NAME
from oos.data import packaged_arm
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.executive.scenario.loader import Scenario
from oos.kin_core import workspace

DEFAULT_ARM = packaged_arm(DEFAULT_ARM_NAME)


def arm_path(scenario: Scenario) -> Path:
    """The scenario's arm file: as written if it exists (relative to the working directory),
    else relative to the scenario's folder or one of its parents (the repository root); the
    LWR 4+ when the scenario names none."""
    if scenario.arm is None:
        return DEFAULT_ARM
    p = Path(scenario.arm)
    if p.is_absolute() or p.exists():
        return p
    for base in Path(scenario.path).resolve().parents:
        if (base / p).exists():
            return base / p
    raise ValueError(f"{scenario.path}: arm: no such file {scenario.arm!r}")


def kinematics_for(scenario: Scenario, db: Path | None = None) -> ArmKinematics:
    """The real kinematics of a scenario: its arm, and the workspace model for its cell edge
    from the cache (`db`, default $OOS_CACHE_DIR), built on first use."""
    arm = kin_core.load_arm(arm_path(scenario))
    settings = workspace.BuildSettings(edge=scenario.edge)
    model, _ = workspace.load_or_build(arm, db or workspace.default_db_path(), settings)
    return ArmKinematics(arm, model)
