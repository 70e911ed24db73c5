"""`oos deploy check|up|netns|down|ground|demo FILE`: run a deployment file (oos.deploy).

    oos deploy check FILE [--figure PNG]   validate, print the plan, draw the topology
    oos deploy up FILE                     every node as a local process, until Ctrl-C / down
    oos deploy netns FILE                  (root) the same, one network namespace per host
    oos deploy down FILE                   remove whatever a run of FILE left (also after a crash)
    oos deploy ground FILE ACTION ...      `oos ground ACTION ...` on the ground host, a client of
                                           its router (in its namespace under netns)
    oos deploy demo [FILE]                 the fleet demo: both servicers exchange a module at once

Exit codes: 0 success, 1 a run that did not end as expected, 2 a file that cannot be used
(the message names the file, entry and field) or namespaces not permitted.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path

from oos.cli.exit_codes import CommandError, ExitCode


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("deploy", help="run a deployment file: routers, hosts, a fleet")
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    c = sub.add_parser("check", help="validate a deployment file and draw its topology")
    c.add_argument("file", type=Path)
    c.add_argument("--figure", type=Path, default=None, help="PNG (default OUT/topology.png)")
    c.add_argument("--out", type=Path, default=None, help="default out/deploy/<name>")
    c.add_argument(
        "--mode",
        choices=["netns", "local"],
        default="netns",
        help="the command lines of up or netns",
    )
    c.set_defaults(run=run_check)
    for name, text in (
        ("up", "start every node as a local process (until Ctrl-C or down)"),
        ("netns", "(root) one network namespace per host, every node in its host's"),
    ):
        u = sub.add_parser(name, help=text)
        u.add_argument("file", type=Path)
        u.add_argument("--out", type=Path, default=None, help="default out/deploy/<name>")
        u.set_defaults(run=run_up, mode="local" if name == "up" else "netns")
    d = sub.add_parser("down", help="remove every process and namespace a run left")
    d.add_argument("file", type=Path)
    d.add_argument("--out", type=Path, default=None)
    d.set_defaults(run=run_down)
    g = sub.add_parser(
        "ground", help="run `oos ground ACTION ...` on the ground host", add_help=False
    )
    g.add_argument("file", type=Path)
    g.set_defaults(run=run_ground, passthrough=True)
    m = sub.add_parser("demo", help="the fleet demo (make demo-fleet)")
    m.add_argument("file", type=Path, nargs="?", default=None, help="default: the packaged fleet")
    m.add_argument("--out", type=Path, default=Path("out/demo-fleet"))
    m.add_argument("--local", action="store_true", help="local processes even as root")
    m.add_argument("--timeout", type=float, default=240.0)
    m.set_defaults(run=run_demo)


def run_check(args: argparse.Namespace) -> int:
    from oos.deploy.deployment import load_deployment
    from oos.deploy.layout import command, place, start_order
    from oos.deploy.supervisor import default_out
    from oos.deploy.topology import draw_topology

    dep = load_deployment(args.file)
    out = args.out or default_out(dep)
    netns = place(dep, "netns", out)
    shown = place(dep, args.mode, out)
    print(f"{args.file}: deployment {dep.name}: {len(dep.hosts)} hosts, {len(dep.nodes)} nodes, "
          f"servicers {', '.join(dep.servicers) or 'none'}")  # fmt: skip
    for host in dep.hosts:
        addrs = [f"{v.ifname} {v.address(host)}/30" for v in netns.veths if host in (v.a, v.b)]
        print(f"  host {host} (namespace {netns.netns(host)}: lo, {', '.join(addrs) or 'no veth'})")
        for n in start_order(dep):
            if n.host == host:
                print(f"    {n.kind:<9} {n.name:<16} oos {' '.join(command(shown, n))}")
    for n in dep.nodes:
        if n.tls is not None and n.kind != "router":
            print(f"  note: {n.entry}: tls {n.tls} checked, not used yet (nodes take no --tls)")
    picture = draw_topology(dep, args.figure or out / "topology.png")
    print(f"topology: {picture}")
    return ExitCode.OK


def run_up(args: argparse.Namespace) -> int:
    """Runs the deployment until SIGINT/SIGTERM (`oos deploy down` sends SIGTERM)."""
    from oos.deploy import netns
    from oos.deploy.deployment import load_deployment
    from oos.deploy.supervisor import Running

    dep = load_deployment(args.file)
    if args.mode == "netns":
        ok, why = netns.permitted()
        if not ok:
            raise CommandError(ExitCode.BAD_INPUT, f"{why}; `oos deploy up` runs it locally")
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    with Running(dep, args.mode, args.out) as running:
        running.start()
        where = "network namespaces" if args.mode == "netns" else "local processes"
        print(f"deployment {dep.name} up as {where}; logs in {running.out / 'logs'}")
        for name, child in running.nodes.children.items():
            print(f"  {name:<16} pid {child.pid}")
        print(f"stop with Ctrl-C or `oos deploy down {args.file}`", flush=True)
        while not stop.wait(0.5):
            for name, code in running.poll():
                print(f"node {name} exited with status {code}: see {running.out / 'logs'}/"
                      f"{name}.log", flush=True)  # fmt: skip
        print(f"deployment {dep.name}: stopping", flush=True)
    return ExitCode.OK


def run_down(args: argparse.Namespace) -> int:
    from oos.deploy.deployment import load_deployment
    from oos.deploy.supervisor import down

    dep = load_deployment(args.file)
    if not down(dep, args.out):
        print(f"oos deploy down: nothing of {dep.name} was running")
    return ExitCode.OK


def run_ground(args: argparse.Namespace) -> int:
    """`oos ground ...` on the ground host of a running deployment."""
    import subprocess

    from oos.deploy.deployment import load_deployment
    from oos.deploy.layout import place
    from oos.deploy.netns import exec_prefix
    from oos.deploy.supervisor import client_flags, default_out, ground_host, read_state

    dep = load_deployment(args.file)
    state = read_state(default_out(dep).resolve())
    mode = str(state.get("mode", "local")) if state else "local"
    layout = place(dep, mode, default_out(dep))
    host = ground_host(dep)
    if not args.rest:
        raise ValueError("oos deploy ground FILE ACTION ...: an action of oos ground is missing")
    cmd = [*exec_prefix(layout.netns(host)), sys.executable, "-m", "oos", "ground", *args.rest]
    return subprocess.call([*cmd, *client_flags(layout, host)])


def run_demo(args: argparse.Namespace) -> int:
    from oos.deploy.fleet_demo import run_fleet_demo

    return run_fleet_demo(args.file, args.out, args.local, args.timeout)
