"""Dispatch benchmark over real Zenoh between real processes.

1. Command round trip: this process plays the executive and sends 1000 `ArmCommand`s (a
   `position_servicer` to where the servicer already is: legal, instant at `--speed 0`) to an
   arm stub process; the time from `get` to the stub's accepting `Ack`. Median and p99.
2. Replanning latency: an executive and an arm stub (which fails one command), the time from
   the failed feedback to the next command the executive dispatches, as seen by a third
   session listening to both (feedback on the arm's key, `step_started` on the executive's).

Run: .venv/bin/python bench/dispatch.py [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import zenoh

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import pose_message
from oos.msgs import keys
from oos.msgs.session import session_config

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = SCENARIOS / "stack-10-move-3.yaml"
NS = "oos/servicer1"


def round_trips(n: int, logs: Path) -> list[float]:
    """Milliseconds from sending each command to its accepting Ack."""
    port = free_port()
    with running_nodes(logs) as nodes:
        nodes.start(
            "sim", ["sim", "--scenario", str(SCENARIO), "--listen", endpoint(port), "--speed", "0"]
        )
        with zenoh.open(session_config(connect=[endpoint(port)])) as s:
            return measure_round_trips(s, n)


def measure_round_trips(s: zenoh.Session, n: int, ns: str = NS) -> list[float]:
    """Over an open session that reaches the arm stub of `ns` (running SCENARIO at speed
    0), directly or through routers: milliseconds from each command to its accepting Ack,
    after 20 not counted."""
    pose = pose_message(load_scenario(SCENARIO).state.pose)
    out: list[float] = []
    fb = s.declare_subscriber(keys.arm_feedback("worker", ns))
    alive = s.liveliness()
    assert wait_for(
        lambda: any(r.ok is not None for r in alive.get(keys.alive("arm-worker", ns), timeout=1)),
        60,
    )
    for i in range(n + 20):
        cmd = msgs.ArmCommand(
            id=f"bench-{i}",
            deadline=time.time() + 30,
            step=msgs.PositionServicer(pose=pose),
        )
        t = time.perf_counter()
        replies = list(
            s.get(
                keys.arm_cmd("worker", ns),
                payload=msgs.encode(cmd),
                timeout=5,
                congestion_control=zenoh.CongestionControl.BLOCK,
            )
        )
        dt = (time.perf_counter() - t) * 1e3
        ack = msgs.decode(replies[0].ok.payload.to_bytes(), msgs.Ack)  # type: ignore[union-attr]
        assert ack.code == msgs.ReplyCode.OK, ack
        if i >= 20:  # warm-up excluded
            out.append(dt)
        while True:  # wait for its terminal feedback before the next command
            sample = fb.recv()
            f = msgs.decode(sample.payload.to_bytes(), msgs.ArmFeedback)
            if f.id == cmd.id and f.terminal:
                break
    return out


def replan_latency(logs: Path, repeats: int) -> list[float]:
    """Milliseconds from a failed feedback to the executive's next dispatch."""
    sc = load_scenario(SCENARIO)
    placements = tuple(placement_message(g) for g in sc.goals)
    out: list[float] = []
    for r in range(repeats):
        exec_port, sim_port = free_port(), free_port()
        with running_nodes(logs / f"run{r}") as nodes:
            nodes.start(
                "exec", ["exec", "--scenario", str(SCENARIO), "--listen", endpoint(exec_port)]
            )
            nodes.start(
                "sim",
                [
                    "sim",
                    "--scenario",
                    str(SCENARIO),
                    "--connect",
                    endpoint(exec_port),
                    "--listen",
                    endpoint(sim_port),
                    "--speed",
                    "0",
                    "--fail",
                    "3",
                ],
            )
            conf = session_config(connect=[endpoint(exec_port), endpoint(sim_port)])
            with zenoh.open(conf) as s:
                fb = s.declare_subscriber(keys.arm_feedback("worker", NS))
                ev = s.declare_subscriber(keys.tm_event(NS))
                status = s.declare_subscriber(keys.tm_status(NS))
                token = s.liveliness().declare_token(keys.alive("ground", NS))  # else it buffers

                def arm_up(status: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]] = status) -> bool:
                    while (x := status.try_recv()) is not None:
                        st = msgs.decode(x.payload.to_bytes(), msgs.Status)
                        if st.links.get("arm-worker") == msgs.LinkState.UP:
                            return True
                    return False

                assert wait_for(arm_up, 60)
                goal = msgs.Goal(id=f"bench{r}", placements=placements)
                list(s.get(keys.tc(NS), payload=msgs.encode(goal), timeout=10))
                # Stale events are told apart by the nodes' own stamps (one clock, one
                # machine); the latency is measured by when this process received each.
                failed: tuple[float, float] | None = None  # (stamp, received)
                deadline = time.monotonic() + 30
                while time.monotonic() < deadline:
                    now = time.perf_counter()
                    while failed is None and (x := fb.try_recv()) is not None:
                        f = msgs.decode(x.payload.to_bytes(), msgs.ArmFeedback)
                        if f.status == msgs.FeedbackStatus.FAILED:
                            failed = (f.time, now)
                    done = False
                    while failed is not None and (e := ev.try_recv()) is not None:
                        event = msgs.decode(e.payload.to_bytes(), msgs.Event)
                        if event.kind == "step_started" and event.time > failed[0]:
                            out.append((now - failed[1]) * 1e3)
                            done = True
                            break
                    if done:
                        break
                    time.sleep(0.0002)
                token.undeclare()  # type: ignore[no-untyped-call]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1000)
    parser.add_argument("--replans", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        rt = sorted(round_trips(args.commands, Path(tmp) / "rt"))
        rp = sorted(replan_latency(Path(tmp) / "replan", args.replans))
    p99 = rt[min(len(rt) - 1, int(0.99 * len(rt)))]
    figures = {
        "commands": len(rt),
        "round_trip_median_ms": round(statistics.median(rt), 3),
        "round_trip_p99_ms": round(p99, 3),
        "replans": len(rp),
        "replan_latency_median_ms": round(statistics.median(rp), 2) if rp else None,
        "replan_latency_max_ms": round(max(rp), 2) if rp else None,
    }
    print(
        f"command round trip over {len(rt)} commands: median {figures['round_trip_median_ms']} ms "
        f"(target <= 2 ms), p99 {figures['round_trip_p99_ms']} ms"
    )
    print(
        f"replanning latency, failure report -> next dispatch, {len(rp)} runs: median "
        f"{figures['replan_latency_median_ms']} ms (target <= 20 ms), "
        f"max {figures['replan_latency_max_ms']} ms"
    )
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
