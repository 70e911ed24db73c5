"""Fixtures for the executive core tests: real kinematics (workspace model built once), and
the node tests' own helper modules on the import path (`core_driver`)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from oos import kin_core
from oos.data import ARMS, SCENARIOS
from oos.executive.domain.arm_kinematics import ArmKinematics
from oos.kin_core import workspace

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))


@pytest.fixture(scope="session")
def arm_kinematics(tmp_path_factory: pytest.TempPathFactory) -> ArmKinematics:
    arm = kin_core.load_arm(ARMS / "lwr4.yaml")
    model, _ = workspace.load_or_build(arm, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return ArmKinematics(arm, model)


@pytest.fixture
def scenarios() -> Path:
    return SCENARIOS
