"""Two servicers at once through one ground router: each executive gets its own goal and
runs only its own arm; the fleet view and the fleet recording keep them apart, and the
fleet recording verifies each executive (`oos replay --verify`)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from deploy_helpers import Fleet, fleet_doc, start_fleet, unique

from oos import msgs
from oos.deploy.fleet_demo import fleet_telemetry
from oos.executive.recording.mcap_log import read_all
from oos.ground.fleet_recording import onboard_servicers, verify_fleet

pytestmark = pytest.mark.usefixtures("netns_permitted", "workspace_built")

SERVICERS = ("servicer1", "servicer2")


@pytest.fixture
def fleet(tmp_path: Path) -> Iterator[Fleet]:
    yield from start_fleet(tmp_path, fleet_doc(unique("fl"), SERVICERS))


def test_two_servicers_at_once_do_not_see_each_others_commands(
    fleet: Fleet, tmp_path: Path
) -> None:
    for s in SERVICERS:
        fleet.submit(s, f"goal-of-{s}")
    code, text = fleet.ground_cmd(
        "watch", "--all", "--until", "done", "--timeout", "150", timeout=180
    )
    assert code == 0, text
    assert "final servicer1: done" in text and "final servicer2: done" in text, text
    code, text = fleet.ground_cmd("status", "--all")
    assert code == 0 and "servicer1" in text and "servicer2" in text, text
    fleet.running.stop_node("recorder")  # it adds each executive's onboard recording
    assert onboard_servicers(fleet.recording()) == {"servicer1": None, "servicer2": None}
    said: list[str] = []
    assert verify_fleet(fleet.recording(), said.append), said
    assert [line.split(":")[0] for line in said] == list(SERVICERS)
    telemetry = fleet_telemetry(fleet.recording())
    for s in SERVICERS:
        other = next(x for x in SERVICERS if x != s)
        fetched = tmp_path / f"{s}.mcap"
        code, text = fleet.ground_cmd("fetch-log", "--servicer", s, "--out", str(fetched))
        assert code == 0, text
        records, _ = read_all(fetched)
        goals = [r.data for r in records if r.topic == "exec/in/tc"]
        assert goals and all(f"goal-of-{s}".encode() in g for g in goals), goals
        commands = [r.topic for r in records if r.topic.endswith("/cmd")]
        assert commands and all(t.startswith(f"oos/{s}/") for t in commands)
        tm = telemetry[s]
        assert tm.status is not None and tm.status.state == msgs.ExecState.DONE
        assert tm.status.goal_id == f"goal-of-{s}"
        assert fleet.executed(s) == tm.status.step_total  # its own plan only, once
        assert tm.gaps() == [] and min(tm.seen) == 1
        assert not any(other in (e.message or "") for e in tm.events)
