"""Fixtures of the `oos` command tests: the executive's test helpers on the import path, and
a workspace cache built once for the child processes."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

EXECUTIVE_TESTS = Path(__file__).resolve().parents[1] / "executive"
if str(EXECUTIVE_TESTS) not in sys.path:
    sys.path.insert(0, str(EXECUTIVE_TESTS))  # fake_kinematics


@pytest.fixture(scope="session")
def cache_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """OOS_CACHE_DIR with the LWR 4+ workspace model already built, for child processes."""
    from oos import kin_core
    from oos.data import ARMS
    from oos.kin_core import workspace

    cache = tmp_path_factory.mktemp("cache")
    workspace.load_or_build(kin_core.load_arm(ARMS / "lwr4.yaml"), cache / "workspace.sqlite")
    return {"OOS_CACHE_DIR": str(cache)}
