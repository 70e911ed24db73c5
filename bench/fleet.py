"""Fleet benchmark: command round trip and telemetry throughput across network namespaces.

Beside the loopback figures (the command round trip of bench/dispatch.py, its own
measuring code, and telemetry between two peers on loopback), the same across a deployment
in network namespaces (oos.deploy): ground host -> ground router -> link simulator (no
shaping, always up) -> onboard router -> arm stub, with one and with two servicers at once.

1. Command round trip: `dispatch.measure_round_trips`, run on the ground host, to each
   servicer's arm (speed 0); with two servicers, both at the same time.
2. Telemetry throughput: a publisher per servicer on its onboard host sends `--messages`
   status-sized messages (congestion control BLOCK, as the executive's telemetry) on
   `oos/<id>/tm/bench`; a subscriber on the ground host counts them: messages and bytes per
   second from the first to the last, and how many arrived.

Needs root (`ip netns`); without it only the loopback figures are measured, and it says so.
The machine-speed probe of bench/paper_tables.py runs before and after.

Run: .venv/bin/python bench/fleet.py [--commands 300] [--messages 20000] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
import zenoh

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from dispatch import SCENARIO, measure_round_trips, round_trips  # noqa: E402
from paper_tables import speed_probe_ms  # noqa: E402

from oos.deploy import netns  # noqa: E402
from oos.deploy.deployment import load_deployment  # noqa: E402
from oos.deploy.processes import endpoint, free_port  # noqa: E402
from oos.deploy.supervisor import Running  # noqa: E402
from oos.msgs import keys  # noqa: E402
from oos.msgs.session import session_config  # noqa: E402
from oos.security import Signer, load_key_file  # noqa: E402

PAYLOAD = 600
"""Bytes of one telemetry message (about a `Status`)."""


def _role_rt(args: argparse.Namespace) -> None:
    """Round trips to one servicer's arm, each command signed with the deployment's onboard
    key as the executive signs them (the arm verifies; the executive sends nothing then)."""
    conf = session_config(args.connect, lease_ms=3000, mode=args.mode)
    ns = keys.namespace(args.servicer)
    key = Path(args.onboard_key)
    state = key.with_name(f"bench-{args.servicer}.seq.sqlite")
    with Signer(load_key_file(key), state, reserve=100) as signer, zenoh.open(conf) as s:
        out = measure_round_trips(
            s,
            args.commands,
            ns,
            lambda c: signer.sign_bytes(c, ns),
            prefix=f"fleet-{time.time_ns()}",
        )
    print(json.dumps(out))


def _role_pub(args: argparse.Namespace) -> None:
    conf = session_config(args.connect, args.listen, lease_ms=3000, mode=args.mode)
    data = b"x" * PAYLOAD
    with zenoh.open(conf) as s:
        pub = s.declare_publisher(
            f"{keys.namespace(args.servicer)}/tm/bench",
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        time.sleep(args.start_in)
        for _ in range(args.messages):
            pub.put(data)
        time.sleep(2.0)  # let the last ones leave before the session closes
    print("{}")


def _role_sub(args: argparse.Namespace) -> None:
    conf = session_config(args.connect, args.listen, lease_ms=3000, mode=args.mode)
    stamps: list[float] = []
    with zenoh.open(conf) as s:
        sub = s.declare_subscriber("oos/*/tm/bench", zenoh.handlers.FifoChannel(1 << 20))
        print("ready", flush=True)
        end = time.monotonic() + args.wait
        while len(stamps) < args.expect and time.monotonic() < end:
            x = sub.try_recv()
            if x is None:
                time.sleep(0.0002)
                continue
            stamps.append(time.perf_counter())
    span = (stamps[-1] - stamps[0]) if len(stamps) > 1 else float("nan")
    n = len(stamps)
    print(
        json.dumps(
            {
                "received": n,
                "msgs_per_s": (n - 1) / span,
                "mb_per_s": (n - 1) * PAYLOAD / span / 1e6,
            }
        )
    )


def _child(prefix: Sequence[str], role: str, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [*prefix, sys.executable, __file__, "--role", role, *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )


def _result(p: subprocess.Popen[str], timeout: float) -> Any:
    out, _ = p.communicate(timeout=timeout)
    return json.loads(out.strip().splitlines()[-1])


def throughput(
    sub_prefix: Sequence[str],
    sub_flags: list[str],
    pubs: list[tuple[Sequence[str], list[str], str]],
    messages: int,
) -> dict[str, float]:
    """Starts the subscriber, then every publisher (prefix, session flags, servicer)."""
    expect = messages * len(pubs)
    sub = _child(sub_prefix, "sub", *sub_flags, "--expect", str(expect), "--wait", "60")
    assert sub.stdout is not None
    assert sub.stdout.readline().strip() == "ready"
    children = [
        _child(pre, "pub", *flags, "--servicer", s, "--messages", str(messages), "--start-in", "2")
        for pre, flags, s in pubs
    ]
    for c in children:
        _result(c, 120)
    got: dict[str, float] = _result(sub, 120)
    got["sent"] = expect
    return got


def fleet_deployment(tmp: Path, servicers: int) -> Path:
    links = [f"space{i}" for i in range(1, servicers + 1)]
    ground: list[dict[str, Any]] = [
        {"kind": "router", "name": "ground", "port": 7447, "connect": links}
    ]
    hosts: dict[str, Any] = {"ground": ground}
    for i in range(1, servicers + 1):
        s = f"servicer{i}"
        ground.append({"kind": "link", "name": f"space{i}", "port": 7460 + i, "target": s})
        hosts[f"{s}-obc"] = [
            {"kind": "router", "name": s, "port": 7450 + i},
            {"kind": "executive", "servicer": s, "scenario": str(SCENARIO)},
            {"kind": "arm", "servicer": s, "scenario": str(SCENARIO), "speed": 0},
        ]
    doc = {"deployment": f"bench{servicers}", "lease_ms": 3000, "hosts": hosts}
    path = tmp / f"bench{servicers}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def across_namespaces(tmp: Path, servicers: int, commands: int, messages: int) -> dict[str, Any]:
    from oos.deploy.fleet_demo import wait_executives, wait_ground_sees

    dep = load_deployment(fleet_deployment(tmp, servicers))
    with Running(dep, "netns", tmp / f"out{servicers}") as running:
        running.start(hold=("link",))
        wait_executives(running, 120)
        for ln in dep.of_kind("link"):
            running.start_node(ln.name)
        wait_ground_sees(running, 30)
        ground = netns.exec_prefix(running.layout.netns("ground"))
        gflags = ["--mode", "client", "--connect", "tcp/127.0.0.1:7447"]
        key = str(running.layout.credentials.onboard_key)
        rts = [_child(ground, "rt", *gflags, "--servicer", s, "--commands", str(commands),
                      "--onboard-key", key)
               for s in dep.servicers]  # fmt: skip
        rt = sorted(x for p in rts for x in _result(p, 300))
        pubs: list[tuple[Sequence[str], list[str], str]] = [
            (netns.exec_prefix(running.layout.netns(f"{s}-obc")),
             ["--mode", "client", "--connect", f"tcp/127.0.0.1:{7450 + i}"], s)
            for i, s in enumerate(dep.servicers, 1)
        ]  # fmt: skip
        tm = throughput(ground, gflags, pubs, messages)
    return {"servicers": servicers, **_rt_figures(rt), **tm}


def _rt_figures(rt: list[float]) -> dict[str, float]:
    rt = sorted(rt)
    return {
        "commands": len(rt),
        "rt_median_ms": round(statistics.median(rt), 3),
        "rt_p99_ms": round(rt[min(len(rt) - 1, int(0.99 * len(rt)))], 3),
    }


def loopback(tmp: Path, commands: int, messages: int) -> dict[str, Any]:
    rt = round_trips(commands, tmp / "rt")
    port = free_port()
    tm = throughput(
        [],
        ["--listen", endpoint(port)],
        [([], ["--connect", endpoint(port)], "servicer1")],
        messages,
    )
    return {"servicers": 1, **_rt_figures(rt), **tm}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=300)
    parser.add_argument("--messages", type=int, default=20000)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--role", choices=["rt", "pub", "sub"], default=None)
    parser.add_argument("--connect", action="append", default=[])
    parser.add_argument("--listen", action="append", default=[])
    parser.add_argument("--mode", default="peer")
    parser.add_argument("--servicer", default="servicer1")
    parser.add_argument("--expect", type=int, default=0)
    parser.add_argument("--wait", type=float, default=60)
    parser.add_argument("--start-in", type=float, default=2.0)
    parser.add_argument("--onboard-key", default=None, help="(role rt) the arm link's key file")
    args = parser.parse_args()
    if args.role is not None:
        {"rt": _role_rt, "pub": _role_pub, "sub": _role_sub}[args.role](args)
        return
    probes = [speed_probe_ms()]
    rows: list[tuple[str, dict[str, Any]]] = []
    with tempfile.TemporaryDirectory() as tmp:
        rows.append(("loopback (peers)", loopback(Path(tmp), args.commands, args.messages)))
        ok, why = netns.permitted()
        if ok:
            for n in (1, 2):
                where = f"namespaces, {n} servicer{'s' if n > 1 else ''}"
                rows.append((where, across_namespaces(Path(tmp), n, args.commands, args.messages)))
        else:
            print(f"namespaces: not measured ({why})")
    probes.append(speed_probe_ms())
    print(f"machine-speed probe: {probes[0]:.1f} ms before, {probes[1]:.1f} ms after")
    print(f"{'path':<26} {'commands':>8} {'RT median':>10} {'RT p99':>8} {'telemetry':>12} "
          f"{'MB/s':>6} {'arrived':>13}")  # fmt: skip
    for name, r in rows:
        print(f"{name:<26} {r['commands']:>8} {r['rt_median_ms']:>8.2f}ms {r['rt_p99_ms']:>6.2f}ms "
              f"{r['msgs_per_s']:>8.0f} m/s {r['mb_per_s']:>6.2f} "
              f"{r['received']:>6}/{r['sent']:<6}")  # fmt: skip
    if args.json:
        print(json.dumps({"speed_probe_ms": probes, "rows": dict(rows)}))


if __name__ == "__main__":
    main()
