"""Restarts across the deployment: the onboard router killed mid-goal, the ground station
gone mid-goal and back."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from pathlib import Path

import pytest
from deploy_helpers import Fleet, fleet_doc, start_fleet, unique, wait

from oos import msgs
from oos.deploy.fleet_demo import fleet_telemetry
from oos.executive.recording.mcap_log import read_all
from oos.ground.watcher import GroundWatcher

pytestmark = pytest.mark.usefixtures("netns_permitted", "workspace_built")


@pytest.fixture
def fleet(tmp_path: Path) -> Iterator[Fleet]:
    yield from start_fleet(tmp_path, fleet_doc(unique("rs")))


def test_onboard_router_killed_and_restarted_mid_goal(fleet: Fleet) -> None:
    """The executive keeps running (the same process), the goal reaches done, and the
    ground catches up: every message from the first to the last."""
    executive = fleet.running.nodes.children["servicer1-exec"]
    fleet.submit("servicer1", "exchange-1")
    wait(lambda: fleet.executed("servicer1") >= 3, 60, "three operators")
    fleet.running.stop_node("servicer1", signal.SIGKILL)
    at_kill = fleet.executed("servicer1")
    fleet.running.start_node("servicer1")
    code, text = fleet.ground_cmd(
        "watch", "--servicer", "servicer1", "--until", "done", "--timeout", "120", timeout=150
    )
    assert code == 0 and "final: done" in text, text
    assert executive.poll() is None, "the executive was not restarted"
    fleet.running.stop_node("recorder")
    tm = fleet_telemetry(fleet.recording())["servicer1"]
    assert tm.status is not None and tm.status.state == msgs.ExecState.DONE
    assert fleet.executed("servicer1") > at_kill  # (after a replan: not the plan's length)
    assert tm.gaps() == [] and min(tm.seen) == 1
    lost = [e.message for e in tm.events if e.kind == "link_lost"]
    assert any("ground" in m for m in lost), lost


def test_ground_station_restarted_gets_the_history_with_fetch_log(
    fleet: Fleet, tmp_path: Path
) -> None:
    """The only ground station (the recorder) stops mid-goal; the goal goes on; a new
    ground station fetches the onboard recording: the whole history, goal to done."""
    fleet.submit("servicer1", "exchange-1")
    wait(lambda: fleet.executed("servicer1") >= 2, 60, "two operators")
    fleet.running.stop_node("recorder")
    code, text = fleet.ground_cmd("status", "--servicer", "servicer1")
    assert code == 0, text
    wait(lambda: fleet.report("servicer1").get("executed") and _done(fleet), 90, "the goal done")
    fetched = tmp_path / "fetched.mcap"
    code, text = fleet.ground_cmd("fetch-log", "--servicer", "servicer1", "--out", str(fetched))
    assert code == 0, text
    records, _ = read_all(fetched)  # a snapshot of a recording being written: no summary yet
    history = GroundWatcher()
    for r in records:
        if r.topic.startswith("oos/servicer1/tm/"):
            history.take(r.topic, r.data)
    kinds = [e.kind for e in history.events]
    assert "tc_accepted" in kinds and "plan_ready" in kinds, kinds
    assert "goal_done" in kinds, kinds
    assert history.gaps() == [] and min(history.seen) == 1
    goals = [r for r in records if r.topic == "exec/in/tc" and b"exchange-1" in r.data]
    assert goals


def _done(fleet: Fleet) -> bool:
    code, text = fleet.ground_cmd("status", "--servicer", "servicer1", "--timeout", "3")
    return code == 0 and "[done]" in text
