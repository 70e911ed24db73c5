"""What the deployment tests do with a deployment: write it, start it in network
namespaces, talk to it from the ground host, and always remove it."""

from __future__ import annotations

import json
import os
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import yaml

from oos.data import SCENARIOS
from oos.deploy import netns
from oos.deploy.deployment import load_deployment
from oos.deploy.fleet_demo import wait_executives, wait_ground_sees
from oos.deploy.supervisor import Running, down, ground_host, process_gone

EXCHANGE = SCENARIOS / "exchange-plate-3x3.yaml"
LEASE_MS = 3000
"""Short enough to see a loss in seconds, long enough not to lapse under CPU load."""


def fleet_doc(
    name: str,
    servicers: tuple[str, ...] = ("servicer1",),
    schedule: dict[str, Any] | None = None,
    speed: float = 4.0,
    recorder: bool = True,
) -> dict[str, Any]:
    """A deployment: a ground host (router, recorder, one link per servicer) and one
    onboard host per servicer (router, executive, arm)."""
    ground: list[dict[str, Any]] = [
        {"kind": "router", "name": "ground", "port": 7447,
         "connect": [f"space-{s}" for s in servicers]},
    ]  # fmt: skip
    hosts: dict[str, Any] = {"ground": ground}
    for i, s in enumerate(servicers):
        ground.append({"kind": "link", "name": f"space-{s}", "port": 7460 + i, "target": s,
                       "schedule": schedule or {}, "latency": 0.02})  # fmt: skip
        hosts[f"{s}-obc"] = [
            {"kind": "router", "name": s, "port": 7450 + i},
            {"kind": "executive", "servicer": s, "scenario": str(EXCHANGE)},
            {"kind": "arm", "servicer": s, "scenario": str(EXCHANGE), "speed": speed},
        ]
    if recorder:
        ground.append({"kind": "recorder", "servicers": "all", "file": "fleet.mcap"})
    return {"deployment": name, "lease_ms": LEASE_MS, "hosts": hosts}


class Fleet:
    """A running deployment and what a test does with it."""

    def __init__(self, running: Running) -> None:
        self.running = running
        self.dep = running.dep
        self.ground = ground_host(self.dep)

    def ground_cmd(self, *args: str, timeout: float = 60) -> tuple[int, str]:
        """`oos ground ARGS` on the ground host, a client of its router."""
        r = self.running.oos(
            self.ground, ["ground", *args, *self.running.client_flags(self.ground)], timeout
        )
        return r.returncode, r.stdout + r.stderr

    def submit(self, servicer: str, goal_id: str) -> None:
        code, text = self.ground_cmd(
            "submit", str(EXCHANGE), "--id", goal_id, "--servicer", servicer
        )
        assert code == 0, text

    def report(self, servicer: str) -> dict[str, Any]:
        """The arm's report (rewritten after every executed step)."""
        arm = next(n for n in self.dep.of_kind("arm") if n.servicer == servicer)
        path = self.running.layout.dir(arm) / f"{arm.name}-report.json"
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return {}
        return data if isinstance(data, dict) else {}

    def executed(self, servicer: str) -> int:
        return len(self.report(servicer).get("executed", []))

    def recording(self) -> Path:
        rec = self.dep.of_kind("recorder")[0]
        return self.running.layout.dir(rec) / str(rec.file)

    def start_links(self) -> None:
        for ln in self.dep.of_kind("link"):
            self.running.start_node(ln.name)

    def log(self, name: str) -> str:
        return self.running.nodes.log(name)


def wait(predicate: Callable[[], object], timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.2)


def start_fleet(tmp: Path, doc: dict[str, Any]) -> Iterator[Fleet]:
    """Starts the deployment (links held until every executive is up), yields, removes."""
    path = tmp / f"{doc['deployment']}.yaml"
    path.write_text(yaml.safe_dump(doc))
    dep = load_deployment(path)
    running = Running(dep, "netns", tmp / "out")
    try:
        running.start(hold=("link",))
        wait_executives(running, 120)
        fleet = Fleet(running)
        fleet.start_links()
        wait_ground_sees(running, 30)
        yield fleet
    finally:
        try:
            running.close()
        finally:
            down(dep, tmp / "out", quiet=True)
            assert not netns.existing(f"oos-{dep.name}-"), "namespaces left behind"


OWNERS = Path(tempfile.gettempdir()) / "oos-test-deployments"
"""One file per deployment a test named (`unique`), holding the pid of the test process."""


def unique(prefix: str) -> str:
    """A deployment name no other run uses, noted in `OWNERS` with this process's pid, so
    that a later run removes its namespaces should this one be killed before its own
    cleanup runs (`sweep_stale`)."""
    name = f"{prefix}-{uuid.uuid4().hex[:6]}"
    OWNERS.mkdir(exist_ok=True)
    (OWNERS / name).write_text(str(os.getpid()))
    return name


def sweep_stale() -> list[str]:
    """Removes the namespaces of deployments named by test processes that are gone (killed
    with their fixtures' finally never run), and their notes; returns the namespaces."""
    removed: list[str] = []
    for note in sorted(OWNERS.glob("*")) if OWNERS.is_dir() else []:
        try:
            pid = int(note.read_text())
        except (OSError, ValueError):
            pid = 0
        if pid > 0 and not process_gone(pid):
            continue
        left = netns.existing(f"oos-{note.name}-")
        netns.remove(left)
        removed += left
        note.unlink(missing_ok=True)
    return removed
