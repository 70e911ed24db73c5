"""`oos deploy up|netns|down` as commands: a supervisor killed with SIGKILL leaves its
nodes and namespaces behind, and `down` finds and removes them; `oos router` on loopback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
import zenoh
from deploy_helpers import unique, wait

from oos.deploy import netns
from oos.deploy.processes import free_port
from oos.deploy.supervisor import MARK, _marked, read_state
from oos.msgs.session import session_config


def routers_only(name: str, ports: tuple[int, int, int]) -> dict[str, Any]:
    """Two hosts, a router each, joined by a link simulator: quick to start."""
    g, link, s = ports
    return {
        "deployment": name,
        "lease_ms": 3000,
        "hosts": {
            "ground": [
                {"kind": "router", "name": "ground", "port": g, "connect": ["space"]},
                {"kind": "link", "name": "space", "port": link, "target": "onboard"},
            ],
            "obc": [{"kind": "router", "name": "onboard", "port": s}],
        },
    }


def deploy(*args: str, cwd: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "oos", "deploy", *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
    )


def down(path: Path, cwd: Path) -> str:
    r = subprocess.run(
        [sys.executable, "-m", "oos", "deploy", "down", str(path)],
        cwd=cwd, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.usefixtures("netns_permitted")
def test_down_removes_what_a_crashed_netns_run_left(tmp_path: Path) -> None:
    name = unique("cr")
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(routers_only(name, (7447, 7461, 7447))))
    sup = deploy("netns", str(path), cwd=tmp_path)
    out = tmp_path / "out" / "deploy" / name
    try:
        wait(lambda: len((read_state(out) or {}).get("nodes", {})) == 3, 60, "three nodes")
        assert sorted(netns.existing(f"oos-{name}-")) == [f"oos-{name}-ground", f"oos-{name}-obc"]
        sup.send_signal(signal.SIGKILL)  # no clean-up at all
        sup.wait(10)
        assert len(_marked(name)) == 3 and netns.existing(f"oos-{name}-")
        said = down(path, tmp_path)
        assert f"namespace oos-{name}-ground" in said and "pid" in said, said
        assert not netns.existing(f"oos-{name}-") and not _marked(name)
        assert read_state(out) is None
        assert "nothing of" in down(path, tmp_path)  # twice is fine
    finally:
        if sup.poll() is None:
            sup.kill()
            sup.wait(10)
        down(path, tmp_path)


def test_up_runs_routers_on_loopback_and_down_stops_them(tmp_path: Path) -> None:
    """Laptop mode: routers as local processes; a client of the ground router sees the
    onboard router's token through the link; down stops the supervisor and its nodes."""
    name = unique("up")
    ports = (free_port(), free_port(), free_port())
    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump(routers_only(name, ports)))
    sup = deploy("up", str(path), cwd=tmp_path)
    try:
        conf = session_config([f"tcp/127.0.0.1:{ports[0]}"], lease_ms=3000, mode="client")
        with zenoh.open(conf) as s:

            def onboard_seen() -> bool:
                got = s.liveliness().get("oos/servicer1/alive/router-onboard", timeout=1)
                return any(r.ok is not None for r in got)

            wait(onboard_seen, 60, "the onboard router's token at the ground")
        down(path, tmp_path)
        assert sup.wait(20) == 0
        assert not _marked(name)
    finally:
        if sup.poll() is None:
            sup.kill()
            sup.wait(10)
        down(path, tmp_path)
    assert MARK not in os.environ


def test_a_killed_runs_namespaces_are_swept_and_a_live_ones_kept(netns_permitted: None) -> None:
    """Namespaces of a deployment whose test process is gone go at the next sweep; those of
    a process still running stay."""
    from deploy_helpers import OWNERS, sweep_stale

    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    dead, live = unique("sw"), unique("sw")
    (OWNERS / dead).write_text(gone.stdout.strip())
    made = [f"oos-{dead}-host", f"oos-{live}-host"]
    try:
        for ns in made:
            netns.ip("netns", "add", ns)
        assert sweep_stale() == [f"oos-{dead}-host"]
        assert netns.existing(f"oos-{dead}-") == [] and not (OWNERS / dead).exists()
        assert netns.existing(f"oos-{live}-") == [f"oos-{live}-host"]  # this process lives
    finally:
        netns.remove([ns for ns in made if netns.existing(ns)])
        (OWNERS / live).unlink(missing_ok=True)
