"""The recording the tests of this folder share: a real `oos demo --record` run (the
executive, the simulated arm and the link as processes)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from oos.data import ARMS, SCENARIOS


@pytest.fixture(scope="session")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`oos demo --record`: the Fig. 4 exchange with an ungraspable face and a blackout.

    The scenario and its arm are copies in `<tmp>/onboard/` (the scenario names the arm by
    a relative path, `arm: arm.yaml`), so a test can take them away as if on another host."""
    from oos import kin_core
    from oos.kin_core import workspace

    tmp = tmp_path_factory.mktemp("rec")
    workspace.load_or_build(
        kin_core.load_arm(ARMS / "lwr4.yaml"), tmp / "cache" / "workspace.sqlite"
    )
    onboard = tmp / "onboard"
    onboard.mkdir()
    (onboard / "arm.yaml").write_text((ARMS / "lwr4.yaml").read_text())
    text = (SCENARIOS / "exchange-plate-3x3.yaml").read_text()
    assert "\narm: lwr4\n" in text
    scenario = onboard / "exchange-plate-3x3.yaml"
    scenario.write_text(text.replace("\narm: lwr4\n", "\narm: arm.yaml\n"))
    out = tmp / "session.mcap"
    env = {**os.environ, "OOS_CACHE_DIR": str(tmp / "cache")}
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "oos",
            "demo",
            "--scenario",
            str(scenario),
            "--record",
            str(out),
            "--out",
            str(tmp / "demo"),
            "--speed",
            "6",
            "--blackout-start",
            "2",
            "--blackout",
            "3",
        ],
        env=env,
        capture_output=True,
        timeout=240,
        check=False,
    )
    assert done.returncode == 0, done.stdout.decode()[-3000:] + done.stderr.decode()[-3000:]
    return out
