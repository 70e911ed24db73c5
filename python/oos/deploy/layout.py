"""Where each node of a deployment runs and the command line it runs with.

Two placements. `local` (`oos deploy up`): every host is this machine, every endpoint is on
loopback, so every listening port of the file must differ. `netns` (`oos deploy netns`): each
host is a Linux network namespace `oos-<deployment>-<host>`; two hosts that talk are joined by
one veth pair `veth<k>` (one end in each namespace) with the addresses 10.77.<k>.1/30 (the
host named first in the file) and 10.77.<k>.2/30, k = 1, 2, ... in the order the connections
first appear. Nothing else: no default route, no interface outside the namespaces. Inside a
namespace a router listens on every address of it (loopback for its own clients, its veths
for the other hosts); a node reaches a node of its own host on 127.0.0.1.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from oos.deploy.deployment import Deployment, DeploymentError, Node
from oos.security.provision import EXECUTIVE_CERT, Credentials, make_credentials

PREFIX = "oos"
SUBNET = "10.77"


def namespace_name(dep: str, host: str) -> str:
    """The network namespace of a host: `oos-<deployment>-<host>`."""
    return f"{PREFIX}-{dep}-{host}"


@dataclass(frozen=True)
class Veth:
    """One veth pair: `k`, and (host, address) at each end."""

    k: int
    a: str
    b: str

    @property
    def ifname(self) -> str:
        return f"veth{self.k}"

    def address(self, host: str) -> str:
        return f"{SUBNET}.{self.k}.{1 if host == self.a else 2}"


@dataclass
class Layout:
    """A deployment placed `local` or in `netns`."""

    dep: Deployment
    mode: str
    out: Path
    veths: list[Veth] = field(default_factory=list)

    def netns(self, host: str) -> str | None:
        return namespace_name(self.dep.name, host) if self.mode == "netns" else None

    def veth(self, h1: str, h2: str) -> Veth | None:
        return next((v for v in self.veths if {v.a, v.b} == {h1, h2}), None)

    def address(self, src: Node, dst: Node) -> str:
        """The address at which `src` reaches `dst`."""
        if self.mode == "local" or src.host == dst.host:
            return "127.0.0.1"
        v = self.veth(src.host, dst.host)
        assert v is not None, (src.name, dst.name)
        return v.address(dst.host)

    def any_address(self) -> str:
        return "127.0.0.1" if self.mode == "local" else "0.0.0.0"

    def dir(self, node: Node) -> Path:
        return self.out / node.host

    @property
    def credentials(self) -> Credentials:
        """The keys the nodes sign and verify with: the folder the file names, else
        `<out>/credentials` (made by `write_files`)."""
        return Credentials(self.dep.credentials or self.out / "credentials")


def place(dep: Deployment, mode: str, out: Path) -> Layout:
    """The layout of `dep` in `mode` (`local` or `netns`)."""
    if mode not in ("local", "netns"):
        raise ValueError(f"placement: expected local or netns, got {mode!r}")
    layout = Layout(dep, mode, out)
    if mode == "local":
        seen: dict[int, Node] = {}
        for n in dep.nodes:
            if n.port is not None:
                if n.port in seen:
                    raise DeploymentError(
                        f"{dep.path}: {n.entry}: port: {n.port} is also {seen[n.port].entry}; "
                        "on one machine every listening port must differ"
                    )
                seen[n.port] = n
        return layout
    order = {h: i for i, h in enumerate(dep.hosts)}
    for src, dst in _connections(dep):
        if src.host != dst.host and layout.veth(src.host, dst.host) is None:
            a, b = sorted((src.host, dst.host), key=order.__getitem__)
            layout.veths.append(Veth(len(layout.veths) + 1, a, b))
    if len(layout.veths) > 254:
        raise DeploymentError(f"{dep.path}: more than 254 host pairs talk to each other")
    return layout


def _connections(dep: Deployment) -> list[tuple[Node, Node]]:
    """(who connects, to whom), in file order."""
    out: list[tuple[Node, Node]] = []
    for n in dep.nodes:
        if n.router is not None:
            out.append((n, dep.node(n.router)))
        for c in n.connect:
            out.append((n, dep.node(c)))
        if n.kind == "link" and n.target is not None:
            out.append((n, dep.node(n.target)))
    return out


def _endpoint(node: Node, address: str, port: int) -> str:
    scheme = "tls" if node.tls is not None and node.kind == "router" else "tcp"
    return f"{scheme}/{address}:{port}"


def command(layout: Layout, n: Node) -> list[str]:
    """The `oos` arguments of node `n` (after `python -m oos`)."""
    dep = layout.dep
    d = layout.dir(n)
    lease = ["--lease-ms", str(dep.lease_ms)]
    args: list[str]
    if n.kind == "router":
        assert n.port is not None
        args = ["router", "--name", n.name, *lease]
        args += ["--listen", _endpoint(n, layout.any_address(), n.port)]
        for c in n.connect:
            far = dep.node(c)
            assert far.port is not None
            args += ["--connect", _endpoint(n, layout.address(n, far), far.port)]
        for s in dep.served(n):
            args += ["--servicer", s]
        if n.tls is not None:
            args += ["--tls", str(n.tls)]
    elif n.kind == "link":
        assert n.target is not None and n.port is not None
        target = dep.node(n.target)
        args = ["link", "--listen", f"{layout.any_address()}:{n.port}"]
        args += ["--target", f"{layout.address(n, target)}:{target.port}"]
        args += ["--schedule", str(d / f"{n.name}-schedule.yaml")]
        if n.latency is not None:
            args += ["--latency", n.latency]
        if n.rate is not None:
            args += ["--rate", n.rate]
    else:
        assert n.router is not None
        router = dep.node(n.router)
        assert router.port is not None
        to = f"tcp/{layout.address(n, router)}:{router.port}"
        session = ["--mode", "client", "--connect", to, *lease]
        if n.kind == "executive":
            assert n.servicer is not None
            args = ["exec", "--servicer", n.servicer, "--scenario", str(n.scenario), *session]
            args += ["--state-db", str(d / f"{n.name}.sqlite")]
            args += layout.credentials.node_flags("exec")
            args += ["--record", str(d / f"{n.name}.mcap")]
            if n.step_timeout is not None:
                args += ["--step-timeout", str(n.step_timeout)]
        elif n.kind == "arm":
            assert n.servicer is not None
            args = ["sim", "--servicer", n.servicer, "--scenario", str(n.scenario), *session]
            args += ["--speed", str(n.speed), "--report", str(d / f"{n.name}-report.json")]
            args += ["--state-file", str(d / f"{n.name}-state.json")]
            args += layout.credentials.node_flags("sim")
            if n.faults is not None:
                args += ["--faults", str(n.faults)]
        elif n.kind == "ground":
            args = ["ground", "watch", *_servicer_flags(dep, n), *session]
            args += layout.credentials.node_flags("ground")
        else:
            assert n.file is not None
            args = ["record", "--out", str(d / n.file), *_servicer_flags(dep, n), *session]
            args += layout.credentials.node_flags("ground")  # it fetches onboard recordings
    return [*args, *n.args]


def _servicer_flags(dep: Deployment, n: Node) -> list[str]:
    if n.servicers is None:
        return ["--all"]
    return [w for s in n.servicers for w in ("--servicer", s)]


def write_files(layout: Layout) -> None:
    """What the nodes read that the deployment holds: each link's schedule, and the
    credentials when the file names none and the run directory has none yet."""
    creds = layout.credentials
    if layout.dep.credentials is None and not creds.operator_key.exists():
        names = {EXECUTIVE_CERT, "ground", "worker", *(n.name for n in layout.dep.nodes)}
        make_credentials(creds.root, sorted(names))
    for n in layout.dep.of_kind("link"):
        d = layout.dir(n)
        d.mkdir(parents=True, exist_ok=True)
        doc = n.schedule_doc
        text = Path(doc).read_text() if isinstance(doc, str) else json.dumps(doc or {})
        (d / f"{n.name}-schedule.yaml").write_text(text)


START_ORDER = ("router", "executive", "arm", "link", "recorder", "ground")
"""Routers first (clients retry, but sooner is calmer), then onboard, then the links, then
the ground stations."""


def start_order(dep: Deployment) -> list[Node]:
    return sorted(dep.nodes, key=lambda n: START_ORDER.index(n.kind))
