"""Dispatch benchmark over real Zenoh between real processes.

1. Command round trip: this process plays the executive and sends 1000 `ArmCommand`s (a
   `position_servicer` to where the servicer already is: legal, instant at `--speed 0`) to an
   arm stub process; the time from `get` to the stub's accepting `Ack`. Median and p99.
2. The same round trip secured, in the same run, against the insecure arm stub of 1: this
   process signs each command as the executive does (its onboard key, sequence numbers
   reserved `arm_link.RESERVE` at a time) and talks to an arm stub that verifies it
   (`--keys`), over mutual TLS with access control (`--tls`), the arm's anti-replay windows
   on the state disk (block ceilings: one fsync per block of numbers, before the first
   command of the block acts). To split the cost: signed over plain TCP, unsigned over TLS,
   and signed + TLS with the windows on /dev/shm (no fsync cost). The five stubs run side by
   side and take blocks of commands in turn, so drift of the machine touches all alike.
3. Replanning latency: an executive and an arm stub (which fails one command), the time from
   the failed feedback to the next command the executive dispatches, as seen by a third
   session listening to both (feedback on the arm's key, `step_started` on the executive's).
4. Verification of a signed goal telecommand in process (`SecurityAssociationDB.verify`,
   bench/verify.py): the parse + canonical form + HMAC check alone, and with the durable
   commit of the anti-replay window, split; and with the arm's block ceilings.

The machine-speed probe (bench/paper_tables.py) is printed beside the figures.

Run: .venv/bin/python bench/dispatch.py [--commands N] [--json]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import zenoh
from bench_nodes import start_exec_and_sim
from paper_tables import speed_probe_ms
from verify import verification

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.executive.node.arm_link import RESERVE
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.executive.world.snapshot import pose_message
from oos.msgs import keys
from oos.msgs.session import TlsOptions, session_config
from oos.security import Signer, load_key_file
from oos.security.provision import Credentials, make_credentials

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = SCENARIOS / "stack-10-move-3.yaml"
NS = "oos/servicer1"


def round_trips(n: int, logs: Path) -> list[float]:
    """Milliseconds from sending each command to its accepting Ack (an insecure stub)."""
    port = free_port()
    with running_nodes(logs) as nodes:
        args = ["--listen", endpoint(port), "--speed", "0", "--insecure"]
        nodes.start("sim", ["sim", "--scenario", str(SCENARIO), *args])
        with zenoh.open(session_config(connect=[endpoint(port)])) as s:
            return measure_round_trips(s, n)


Encode = Callable[[msgs.ArmCommand], bytes]


def measure_round_trips(
    s: zenoh.Session,
    n: int,
    ns: str = NS,
    encode: Encode = msgs.encode,
    warmup: int = 20,
    prefix: str = "bench",
) -> list[float]:
    """Over an open session that reaches the arm stub of `ns` (running SCENARIO at speed
    0), directly or through routers: milliseconds from each command to its accepting Ack,
    after `warmup` not counted. `encode` makes the payload (and signs it, for a stub that
    verifies); ids are `<prefix>-<i>`."""
    pose = pose_message(load_scenario(SCENARIO).state.pose)
    out: list[float] = []
    fb = s.declare_subscriber(keys.arm_feedback("worker", ns))
    alive = s.liveliness()
    assert wait_for(
        lambda: any(r.ok is not None for r in alive.get(keys.alive("arm-worker", ns), timeout=1)),
        60,
    )
    for i in range(n + warmup):
        cmd = msgs.ArmCommand(
            id=f"{prefix}-{i}",
            deadline=time.time() + 30,
            step=msgs.PositionServicer(pose=pose),
        )
        t = time.perf_counter()
        replies = list(
            s.get(
                keys.arm_cmd("worker", ns),
                payload=encode(cmd),
                timeout=5,
                congestion_control=zenoh.CongestionControl.BLOCK,
            )
        )
        dt = (time.perf_counter() - t) * 1e3
        ack = msgs.decode(replies[0].ok.payload.to_bytes(), msgs.Ack)  # type: ignore[union-attr]
        assert ack.code == msgs.ReplyCode.OK, ack
        if i >= warmup:
            out.append(dt)
        while True:  # wait for its terminal feedback before the next command
            sample = fb.recv()
            f = msgs.decode(sample.payload.to_bytes(), msgs.ArmFeedback)
            if f.id == cmd.id and f.terminal:
                break
    fb.undeclare()  # type: ignore[no-untyped-call]
    return out


SECURE_LINKS = (
    "plain",
    "signed",
    "TLS",
    "signed+TLS",
    "signed+TLS, windows on /dev/shm",
)
"""The rows of `secure_round_trips`: plain TCP, unsigned, to an insecure stub; signed over
plain TCP; unsigned over TLS (an insecure stub with TLS); signed over TLS, the arm's windows
on the state disk; the same with them on /dev/shm."""


def secure_round_trips(n: int, logs: Path, block: int = 50) -> dict[str, list[float]]:
    """Milliseconds per command of each row of SECURE_LINKS, `n` each, blocks of `block` in
    turn. Every verifying stub has a window file of its own: with block ceilings, a stub
    sharing another's file would refuse the numbers below the other's ceiling."""
    creds = make_credentials(logs / "keys")
    ports = [free_port() for _ in SECURE_LINKS]
    shm = Path(tempfile.mkdtemp(dir="/dev/shm")) if Path("/dev/shm").is_dir() else logs
    base = ["sim", "--scenario", str(SCENARIO), "--speed", "0"]
    signed = [*base, *creds.node_flags("sim")]
    tls = ["--tls", str(creds.tls)]
    windows = logs / "windows"
    flags = [
        [*base, "--insecure"],
        [*signed, "--sa-state", str(windows / "signed.sqlite")],
        [*base, *tls, "--insecure"],
        [*signed, *tls, "--sa-state", str(windows / "signed-tls.sqlite")],
        [*signed, *tls, "--sa-state", str(shm / "windows.sqlite")],
    ]
    with running_nodes(logs) as nodes, contextlib.ExitStack() as stack:
        stack.callback(shutil.rmtree, shm, True)
        for i, (args, port) in enumerate(zip(flags, ports, strict=True)):
            nodes.start(f"sim-{i}", [*args, "--listen", endpoint(port)])
        sessions = [
            stack.enter_context(zenoh.open(_tls_config(creds, p) if "--tls" in f else _tcp(p)))
            for f, p in zip(flags, ports, strict=True)
        ]
        signer = stack.enter_context(
            Signer(load_key_file(creds.onboard_key), logs / "arm-signer.sqlite", reserve=RESERVE)
        )

        def sign(c: msgs.ArmCommand) -> bytes:
            return signer.sign_bytes(c, NS)

        encoders = [sign if "--keys" in f else msgs.encode for f in flags]
        out: dict[str, list[float]] = {name: [] for name in SECURE_LINKS}
        for b in range(-(-n // block)):
            for name, s, encode in zip(SECURE_LINKS, sessions, encoders, strict=True):
                k = min(block, n - b * block)
                warm = 20 if b == 0 else 0
                out[name] += measure_round_trips(s, k, NS, encode, warm, f"b{b}")
        for name in nodes.children:
            assert "Traceback" not in nodes.log(name), nodes.log(name)
    return out


def _tcp(port: int) -> zenoh.Config:
    """A plain TCP session to the endpoint on `port`."""
    return session_config(connect=[endpoint(port)])


def _tls_config(creds: Credentials, port: int) -> zenoh.Config:
    """A session of the executive's certificate, to the TLS endpoint on `port`."""
    options = TlsOptions(creds.tls, "executive", "executive")
    return session_config(connect=[endpoint(port)], tls=options)


def replan_latency(logs: Path, repeats: int) -> list[float]:
    """Milliseconds from a failed feedback to the executive's next dispatch."""
    sc = load_scenario(SCENARIO)
    placements = tuple(placement_message(g) for g in sc.goals)
    creds = make_credentials(logs / "keys")
    out: list[float] = []
    for r in range(repeats):
        with running_nodes(logs / f"run{r}") as nodes:
            state_db = logs / f"run{r}" / "exec.sqlite"
            exec_port, sim_port = start_exec_and_sim(
                nodes, creds, SCENARIO, state_db, sim_flags=["--fail", "3"]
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
                with Signer.from_key_file(creds.operator_key) as ground:
                    signed = ground.sign_bytes(goal, NS)
                list(s.get(keys.tc(NS), payload=signed, timeout=10))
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


def _ms(samples: list[float]) -> tuple[float, float]:
    """(median, p99) of `samples`, rounded."""
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return round(statistics.median(ordered), 3), round(p99, 3)


def verification_figures(n: int, tmp: Path) -> dict[str, float]:
    """Verification of the goal telecommand of SCENARIO, signed, in process (microseconds):
    `check` (parse, canonical form, HMAC), `durable` (verify, the window committed),
    `commit` (the difference of the medians), `no_fsync` (verify with synchronous=OFF),
    `blocks` (verify with the arm's block ceilings)."""
    placements = tuple(map(placement_message, load_scenario(SCENARIO).goals))
    goal = msgs.Goal(id="g-1", sender="ground-1", placements=placements)
    rows, size = verification(tmp, json.loads(msgs.encode(goal)), n)
    names = {
        "check": "check",
        "durable": "verify",
        "no_fsync": "verify_no_fsync",
        "blocks": "verify_blocks",
    }
    figures = {
        f"verify_{name}_{q}_us": float(rows[row][f"{q}_us"])
        for name, row in names.items()
        for q in ("median", "p99")
    }
    commit = figures["verify_durable_median_us"] - figures["verify_check_median_us"]
    figures["verify_commit_median_us"] = round(commit, 1)
    figures["verify_payload_bytes"] = size
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1000)
    parser.add_argument("--replans", type=int, default=5)
    parser.add_argument("--verifies", type=int, default=1000, help="durable verifications")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    probe_before = speed_probe_ms()
    with tempfile.TemporaryDirectory() as tmp:
        secured = secure_round_trips(args.commands, Path(tmp) / "secure")
        rp = sorted(replan_latency(Path(tmp) / "replan", args.replans))
        (Path(tmp) / "verify").mkdir()
        ver = verification_figures(args.verifies, Path(tmp) / "verify")
    probe_after = speed_probe_ms()
    rt = secured[SECURE_LINKS[0]]
    plain_median, plain_p99 = _ms(rt)
    figures: dict[str, float | int | None] = {
        "probe_before_ms": round(probe_before, 1),
        "probe_after_ms": round(probe_after, 1),
        "commands": len(rt),
        "round_trip_median_ms": plain_median,
        "round_trip_p99_ms": plain_p99,
        "replans": len(rp),
        "replan_latency_median_ms": round(statistics.median(rp), 2) if rp else None,
        "replan_latency_max_ms": round(max(rp), 2) if rp else None,
        **ver,
    }
    print(f"machine-speed probe {probe_before:.1f} ms before, {probe_after:.1f} ms after")
    print(
        f"command round trip over {len(rt)} commands: median {plain_median} ms "
        f"(target <= 2 ms), p99 {plain_p99} ms"
    )
    row_keys = ("signed_tcp", "tls", "secure", "secure_shm")
    for name, key in zip(SECURE_LINKS[1:], row_keys, strict=True):
        median, p99 = _ms(secured[name])
        figures[f"round_trip_{key}_median_ms"] = median
        figures[f"round_trip_{key}_p99_ms"] = p99
        figures[f"round_trip_{key}_ratio"] = round(median / plain_median, 2)
        target = " (target <= 1.5x)" if key == "secure" else ""
        print(
            f"  {name}: median {median} ms = {median / plain_median:.2f}x plain{target}, "
            f"p99 {p99} ms"
        )
    print(
        f"replanning latency, failure report -> next dispatch, {len(rp)} runs: median "
        f"{figures['replan_latency_median_ms']} ms (target <= 20 ms), "
        f"max {figures['replan_latency_max_ms']} ms"
    )
    print(
        f"verification of a signed goal telecommand ({ver['verify_payload_bytes']} bytes), "
        "in process, per telecommand:"
    )
    print(
        f"  parse + canonical form + HMAC: median {ver['verify_check_median_us']} us, "
        f"p99 {ver['verify_check_p99_us']} us (target <= 50 us)"
    )
    print(
        f"  verify with the window committed (synchronous=FULL): median "
        f"{ver['verify_durable_median_us']} us, p99 {ver['verify_durable_p99_us']} us; of "
        f"which the durable commit {ver['verify_commit_median_us']} us"
    )
    print(
        f"  the window's SQLite work without its fsync: median {ver['verify_no_fsync_median_us']}"
        f" us, p99 {ver['verify_no_fsync_p99_us']} us"
    )
    print(
        f"  verify with the arm's block ceilings (a commit per {RESERVE} numbers): median "
        f"{ver['verify_blocks_median_us']} us, p99 {ver['verify_blocks_p99_us']} us"
    )
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
