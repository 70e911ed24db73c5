"""Fixtures for the deployment tests: real routers, executives, arms and link simulators in
real Linux network namespaces (`oos deploy netns`), one namespace per host.

Each test module runs its own deployment with a name of its own (so namespaces never clash
with another run), and always removes it: `Running.close()` in the fixture's finally and
`oos deploy down`'s function after it, whatever happened (deploy_helpers.start_fleet). A run
killed before that (SIGKILL, a timeout) cannot clean up: each deployment name is noted with
its test process's pid, and the first deployment test of a later run removes the namespaces
of names whose process is gone (deploy_helpers.sweep_stale). Tests that need namespaces are
skipped, with the reason, only where `ip netns add` is not permitted.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from deploy_helpers import EXCHANGE, sweep_stale  # noqa: E402

from oos.deploy import netns  # noqa: E402
from oos.executive.scenario.loader import load_scenario  # noqa: E402


@pytest.fixture(scope="session")
def netns_permitted() -> None:
    ok, why = netns.permitted()
    if not ok:
        pytest.skip(f"network namespaces are not permitted on this machine: {why}")
    sweep_stale()  # what a killed earlier run left behind


@pytest.fixture(scope="session")
def workspace_built() -> None:
    """The workspace model in the default cache before any executive starts (so two
    executives starting at once do not both build it)."""
    from oos.executive.domain.arm_files import kinematics_for

    kinematics_for(load_scenario(EXCHANGE))
