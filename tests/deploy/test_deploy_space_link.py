"""One servicer across three network stacks: ground router -> link simulator -> onboard
router -> executive -> arm, with a ground blackout while the goal runs."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from deploy_helpers import Fleet, fleet_doc, start_fleet, unique

from oos import msgs
from oos.deploy.fleet_demo import fleet_telemetry

pytestmark = pytest.mark.usefixtures("netns_permitted", "workspace_built")

BLACKOUT = {"blackouts": [{"start": 8, "duration": 5}]}
"""After the goal is sent (a few seconds after the link starts), while it runs (speed 2)."""


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    tmp = tmp_path_factory.mktemp("space-link")
    for fleet in start_fleet(tmp, fleet_doc(unique("sl"), schedule=BLACKOUT, speed=2)):
        fleet.submit("servicer1", "exchange-1")
        code, text = fleet.ground_cmd(
            "watch", "--servicer", "servicer1", "--until", "done", "--timeout", "120", timeout=150
        )
        fleet.running.stop_node("recorder")  # its file complete
        yield {"fleet": fleet, "watch": (code, text), "recording": fleet.recording()}


def test_a_goal_through_both_routers_and_the_link_reaches_done(run: dict[str, Any]) -> None:
    code, text = run["watch"]
    assert code == 0, text
    assert "final: done" in text
    fleet: Fleet = run["fleet"]
    tm = fleet_telemetry(run["recording"])["servicer1"]
    assert tm.status is not None and tm.status.state == msgs.ExecState.DONE
    assert fleet.executed("servicer1") == tm.status.step_total > 0


def test_a_contact_gap_buffers_telemetry_and_delivers_all_of_it(run: dict[str, Any]) -> None:
    tm = fleet_telemetry(run["recording"])["servicer1"]
    lost = [e for e in tm.events if e.kind == "link_lost" and "ground" in e.message]
    back = [e for e in tm.events if e.kind == "link_restored" and "ground" in e.message]
    assert lost and back, [e.message for e in tm.events]
    # What the executive said while the ground was gone reached the ground afterwards...
    during = [s for s in tm.seen if lost[0].seq < s < back[-1].seq]
    assert during
    # ...and nothing is missing, from the first message to the last.
    assert tm.gaps() == []
    assert min(tm.seen) == 1  # the executive counts from 1


def test_the_schedule_was_the_one_the_relay_ran(run: dict[str, Any]) -> None:
    log = run["fleet"].log("space-servicer1")
    assert "link: down at 8.00 s" in log and "link: up at 13.00 s" in log, log
