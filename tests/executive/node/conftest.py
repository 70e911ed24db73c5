"""Fixtures for the executive core tests: real kinematics (workspace model built once)."""

from __future__ import annotations

from pathlib import Path

import pytest

import kin_core
from executive.domain.arm_kinematics import ArmKinematics
from kin_core import workspace

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def arm_kinematics(tmp_path_factory: pytest.TempPathFactory) -> ArmKinematics:
    arm = kin_core.load_arm(ROOT / "data" / "arms" / "lwr4.yaml")
    model, _ = workspace.load_or_build(arm, tmp_path_factory.mktemp("ws") / "workspace.sqlite")
    return ArmKinematics(arm, model)


@pytest.fixture
def scenarios() -> Path:
    return ROOT / "data" / "scenarios"
