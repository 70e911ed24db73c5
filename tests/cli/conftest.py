"""Fixtures of the `oos` command tests: the executive's test helpers on the import path (the
workspace cache of the child processes is `cache_env` of tests/conftest.py)."""

from __future__ import annotations

import sys
from pathlib import Path

EXECUTIVE_TESTS = Path(__file__).resolve().parents[1] / "executive"
if str(EXECUTIVE_TESTS) not in sys.path:
    sys.path.insert(0, str(EXECUTIVE_TESTS))  # fake_kinematics
