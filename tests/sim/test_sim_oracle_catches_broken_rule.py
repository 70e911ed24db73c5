"""A rule broken in the executive is caught by the arm stub, which judges with its oracle.

Two ways: in this process (the broken executive's planner makes a plan, the stub's ground
truth refuses its illegal step), and end to end (a real `oos exec` and a real `oos sim`,
each started through `broken_rule_exec.py`, so the rule is broken in both processes as a
wrong line in the executive's source would be; a ground station sends the goal): the stub
refuses the step with INFEASIBLE naming the rule, the executive replans into the same wall
and ends holding safe, never `done`, and the true world breaks no invariant. Had the stub
judged with the executive's rules, it would have agreed with the mistake.

The scenario is the Fig. 4 exchange: M4 sits in the middle of a 3 x 3 plate with only two
empty neighbours, so the honest plan first moves a neighbour away; the broken one picks M4
at once.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest
import yaml
import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.ground.station import send
from oos.ground.watcher import GroundWatcher
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.security import Signer
from oos.security.provision import Credentials
from oos.sim.faults import FaultPlan
from oos.sim.truth import GroundTruth

HERE = Path(__file__).resolve().parent
LAUNCHER = HERE / "broken_rule_exec.py"
EXCHANGE = SCENARIOS / "exchange-plate-3x3.yaml"
NS = "oos/oracletest"
LEASE = 500
RULE = "M4 at [1, 1, 0] is not accessible: 2 empty neighbour cells, need 3"
"""The oracle's sentence for the broken rule, naming the module, its cell and the count."""


def exchange_goal() -> msgs.Goal:
    doc = yaml.safe_load(EXCHANGE.read_text())
    placements = tuple(
        msgs.Placement(
            module=g["module"], cell=tuple(g["cell"]), orientation=tuple(g["orientation"])
        )
        for g in doc["goal"]
    )
    return msgs.Goal(id="g1", placements=placements)


def test_the_broken_planner_s_pick_is_refused_by_the_ground_truth(
    monkeypatch: pytest.MonkeyPatch, sim_env: dict[str, str]
) -> None:
    sys.path.insert(0, str(HERE))
    try:
        import broken_rule_exec
    finally:
        sys.path.remove(str(HERE))
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.domain.planner import plan_goals
    from oos.executive.domain.steps import step_message
    from oos.executive.scenario.loader import load_scenario
    from oos.executive.world.state import WorldState

    monkeypatch.setenv("OOS_CACHE_DIR", sim_env["OOS_CACHE_DIR"])
    monkeypatch.setattr(WorldState, "empty_neighbours", WorldState.empty_neighbours)
    broken_rule_exec.break_three_free_sides()  # undone by monkeypatch at the end
    sc = load_scenario(EXCHANGE)
    out = plan_goals(sc.state, sc.goals, kinematics_for(sc))
    assert out.steps is not None, out.failure
    picks = [s for s in out.steps if s["op"] == "pick"]
    assert picks[0]["module"] == "M4"  # walled in: the honest planner moves a neighbour first
    truth = GroundTruth.from_scenario(EXCHANGE, FaultPlan())
    refusals = []
    for i, step in enumerate(out.steps):
        outcome = truth.execute(f"c{i}", step_message(step))
        if not outcome.ok:
            refusals.append((step["op"], outcome.code, outcome.message))
            break
    assert refusals == [
        ("pick", msgs.ReplyCode.INFEASIBLE, f"pick(worker, M4, {picks[0]['face']}): {RULE}")
    ]
    assert truth.violations == []
    assert truth.world.at["M4"] == (1, 1, 0) and truth.world.grasp is None


class Station:
    """A ground station: one session that signs telecommands and collects telemetry."""

    def __init__(self, port: int, signer: Signer) -> None:
        self.session = zenoh.open(session_config(connect=[endpoint(port)], lease_ms=LEASE))
        self.sub = self.session.declare_subscriber(keys.all_tm(NS))
        self.token = self.session.liveliness().declare_token(keys.alive("ground", NS))
        self.watcher = GroundWatcher()
        self.signer = signer

    def until(self, predicate: object, timeout: float) -> bool:
        assert callable(predicate)

        def drained() -> object:
            while (s := self.sub.try_recv()) is not None:
                self.watcher.take(str(s.key_expr), s.payload.to_bytes())
            return predicate()

        return wait_for(drained, timeout)

    def arm_up(self) -> bool:
        status = self.watcher.status
        return status is not None and status.links.get("arm-worker") == msgs.LinkState.UP


@pytest.fixture
def station(credentials: Credentials, tmp_path: Path) -> Iterator[object]:
    opened: list[Station] = []
    signer = Signer.from_key_file(credentials.operator_key, tmp_path / "operator.seq.sqlite")

    def open_at(port: int) -> Station:
        opened.append(Station(port, signer))
        return opened[-1]

    yield open_at
    for st in opened:
        st.session.close()
    signer.close()


def test_a_rule_broken_in_the_executive_is_caught_by_the_stub_end_to_end(
    tmp_path: Path, sim_env: dict[str, str], credentials: Credentials, station: object
) -> None:
    assert callable(station)
    port = free_port()
    report = tmp_path / "report.json"
    exec_args = ["exec", "--scenario", str(EXCHANGE), "--listen", endpoint(port),
                 "--state-db", str(tmp_path / "exec.sqlite"), "--lease-ms", str(LEASE),
                 "--step-timeout", "10", "--servicer", "oracletest",
                 *credentials.node_flags("exec")]  # fmt: skip
    sim_args = ["sim", "--scenario", str(EXCHANGE), "--connect", endpoint(port), "--speed", "20",
                "--lease-ms", str(LEASE), "--report", str(report), "--servicer", "oracletest",
                *credentials.node_flags("sim")]  # fmt: skip
    with running_nodes(tmp_path / "logs") as nodes:
        nodes.start("exec", exec_args, sim_env, prefix=[sys.executable, str(LAUNCHER)])
        nodes.start("sim", sim_args, sim_env, prefix=[sys.executable, str(LAUNCHER)])
        st = station(port)
        logs = lambda: nodes.log("exec")[-3000:] + nodes.log("sim")[-3000:]  # noqa: E731
        assert st.until(st.arm_up, 60), logs()
        ack = send(st.session, NS, exchange_goal(), timeout=30, signer=st.signer)
        assert ack.code == msgs.ReplyCode.OK, (ack, logs())
        assert st.until(st.watcher.finished, 240), logs()
    status = st.watcher.status
    assert status is not None and status.state == msgs.ExecState.HOLDING_SAFE, status
    # The executive planned the illegal pick: its rule was broken.
    first = st.watcher.plans[0].steps
    assert next(s for s in first if isinstance(s, msgs.Pick)).module == "M4"
    # The stub refused it, with the rule in words; the executive was told.
    refused = [e.message for e in st.watcher.events if e.kind == msgs.EventKind.STEP_FAILED]
    assert refused and all("refused: INFEASIBLE pick(worker, M4, " in m for m in refused), refused
    assert all(m.endswith(RULE) for m in refused), refused
    # Nothing illegal reached the true world: M4 where it was, no invariant broken.
    truth = json.loads(report.read_text())
    assert truth["violations"] == []
    world = msgspec.convert(truth["world"], msgs.WorldSnapshot)
    assert {m.id: tuple(m.cell) for m in world.modules}["M4"] == (1, 1, 0)
    assert world.grasped is None
