"""The deployment file: which hosts, which oos nodes on each, how they reach each other.

    deployment: fleet        # names everything: namespaces oos-fleet-<host>, out/deploy/fleet
    lease_ms: 3000           # every node's --lease-ms (default 3000)
    credentials: keys/       # optional: a folder of security.provision.make_credentials
    hosts:
      ground:
        - {kind: router, name: ground, port: 7447, connect: [space1, space2]}
        - {kind: link, name: space1, port: 7461, target: servicer1, schedule: contact.yaml}
        - {kind: recorder, servicers: all}
      servicer1-obc:
        - {kind: router, name: servicer1, port: 7447, servicers: [servicer1]}
        - {kind: executive, servicer: servicer1, scenario: exchange-plate-3x3.yaml}
        - {kind: arm, servicer: servicer1, scenario: exchange-plate-3x3.yaml, speed: 4}

Every entry of a host is one process. `router` (oos router) listens on `port`, connects to
the routers and links named in `connect`, and serves `servicers` (default: every servicer
of the deployment). `link` (oos link) listens on `port` and relays to the router `target`,
following `schedule` (a file, relative to this one, or the schedule itself) with `latency`
and `rate` as `oos link` takes them. `executive` (oos exec) and `arm` (oos sim) run one
servicer's `scenario`; `ground` (oos ground watch) and `recorder` (oos record) are ground
stations of `servicers` (a list, or `all`). A node other than a router or link is a client
of `router` (default: the one router of its host). `tls: DIR` (per node, or at the top for
all) names a directory of `oos keys certs` holding `<node name>.pem` and `.key`.

`credentials: DIR` (relative to this file) names the keys every node signs or verifies
with, in the layout of `security.provision.make_credentials` (`ground/operator.key.json`,
`ground/observer.key.json`, `onboard/arm.key.json`, `tls/`): the executives accept
telecommands signed with `ground/`, the arms commands signed with `onboard/`, the ground
stations and recorders sign with the operator key. Without it, `oos deploy up` makes a set
in the run directory (`<out>/credentials`) the first time and uses it from then on, so a
deployment runs signed without any setup; a real one names its own.

`load_deployment` checks everything it can without running anything; an error names the
file, the entry (`hosts.ground[1] (link space1)`) and the field.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from oos.executive.scenario.loader import read_yaml
from oos.msgs.keys import namespace
from oos.sim.schedule import Schedule, ScheduleError, load_schedule, parse_schedule

KINDS = ("router", "link", "executive", "arm", "ground", "recorder")
CLIENT_KINDS = ("executive", "arm", "ground", "recorder")
DEFAULT_LEASE_MS = 3000
_NAME = re.compile(r"^[a-z0-9]([a-z0-9-]{0,30}[a-z0-9])?$")

_FIELDS: dict[str, set[str]] = {
    "router": {"port", "connect", "servicers"},
    "link": {"port", "target", "schedule", "latency", "rate"},
    "executive": {"servicer", "scenario", "router", "step_timeout"},
    "arm": {"servicer", "scenario", "router", "speed", "faults"},
    "ground": {"servicers", "router"},
    "recorder": {"servicers", "router", "file"},
}
_COMMON = {"kind", "name", "tls", "args"}


class DeploymentError(ValueError):
    """A deployment file that cannot be used; the message names file, entry and field."""


@dataclass(frozen=True)
class Node:
    """One process of a deployment."""

    name: str
    kind: str
    host: str
    entry: str
    """Where it is in the file, for messages: `hosts.ground[1] (link space1)`."""
    port: int | None = None
    connect: tuple[str, ...] = ()
    servicer: str | None = None
    servicers: tuple[str, ...] | None = None
    """Routers, ground stations and recorders: the servicers they serve; None = all."""
    router: str | None = None
    target: str | None = None
    scenario: Path | None = None
    schedule: Schedule | None = None
    schedule_doc: Any = None
    latency: str | None = None
    rate: str | None = None
    speed: float | None = None
    faults: Path | None = None
    step_timeout: float | None = None
    file: str | None = None
    tls: Path | None = None
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class Deployment:
    """A validated deployment file."""

    name: str
    path: Path
    lease_ms: int
    hosts: tuple[str, ...]
    nodes: tuple[Node, ...]
    servicers: tuple[str, ...] = field(default=())
    credentials: Path | None = None
    """The credentials folder the file names (None: made in the run directory)."""

    def node(self, name: str) -> Node:
        return next(n for n in self.nodes if n.name == name)

    def on(self, host: str) -> list[Node]:
        return [n for n in self.nodes if n.host == host]

    def of_kind(self, kind: str) -> list[Node]:
        return [n for n in self.nodes if n.kind == kind]

    def served(self, node: Node) -> tuple[str, ...]:
        """The servicers a router, ground station or recorder serves."""
        return self.servicers if node.servicers is None else node.servicers


class _Ctx:
    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, entry: str, fld: str | None, msg: str) -> DeploymentError:
        where = f"{entry}: {fld}" if fld else entry
        return DeploymentError(f"{self.path}: {where}: {msg}")


def load_deployment(path: str | Path) -> Deployment:
    """Read and validate a deployment file."""
    p = Path(path)
    return parse_deployment(read_yaml(p, DeploymentError), p)


def parse_deployment(doc: Any, path: Path) -> Deployment:
    """Validate a parsed deployment document (`path` names it and anchors relative paths)."""
    ctx = _Ctx(path)
    if not isinstance(doc, dict):
        raise ctx.fail("top level", None, "expected a mapping with deployment and hosts")
    unknown = set(doc) - {"deployment", "lease_ms", "hosts", "tls", "credentials"}
    if unknown:
        raise ctx.fail("top level", sorted(unknown)[0], "unknown field")
    name = _label(ctx, "top level", "deployment", doc.get("deployment"))
    lease = doc.get("lease_ms", DEFAULT_LEASE_MS)
    if isinstance(lease, bool) or not isinstance(lease, int) or lease < 100:
        raise ctx.fail("top level", "lease_ms", f"expected an integer >= 100, got {lease!r}")
    default_tls = _path(ctx, "top level", "tls", doc.get("tls"))
    credentials = _path(ctx, "top level", "credentials", doc.get("credentials"))
    if credentials is not None:
        _check_credentials(ctx, credentials)
    hosts = doc.get("hosts")
    if not isinstance(hosts, dict) or not hosts:
        raise ctx.fail("top level", "hosts", "expected a mapping of host name -> list of nodes")
    nodes: list[Node] = []
    for host, entries in hosts.items():
        _label(ctx, "hosts", f"host name {host!r}", host)
        if not isinstance(entries, list) or not entries:
            raise ctx.fail(f"hosts.{host}", None, "expected a non-empty list of nodes")
        for i, raw in enumerate(entries):
            nodes.append(_node(ctx, str(host), i, raw, default_tls))
    servicers = tuple(
        dict.fromkeys(n.servicer for n in nodes if n.kind == "executive" and n.servicer)
    )
    dep = Deployment(
        name, path, lease, tuple(str(h) for h in hosts), tuple(nodes), servicers, credentials
    )
    _check_links(ctx, dep)
    dep = replace(dep, nodes=tuple(_with_router(ctx, dep, n) for n in dep.nodes))
    _check_ports(ctx, dep)
    _check_tls(ctx, dep)
    return dep


def _check_credentials(ctx: _Ctx, root: Path) -> None:
    """The key files the nodes read from a credentials folder must be there."""
    from oos.security.provision import Credentials

    creds = Credentials(root)
    for p in (creds.operator_key, creds.onboard_key):
        if not p.is_file():
            raise ctx.fail(
                "top level",
                "credentials",
                f"{p}: missing (make the folder with security.provision.make_credentials, "
                "or leave credentials out: oos deploy up makes one in its run directory)",
            )


def _label(ctx: _Ctx, entry: str, fld: str, v: Any) -> str:
    if not isinstance(v, str) or not _NAME.match(v):
        raise ctx.fail(entry, fld, f"expected a name of a-z, 0-9 and '-' (at most 32), got {v!r}")
    return v


def _path(ctx: _Ctx, entry: str, fld: str, v: Any) -> Path | None:
    if v is None:
        return None
    if not isinstance(v, str) or not v:
        raise ctx.fail(entry, fld, f"expected a path, got {v!r}")
    return (ctx.path.parent / v).resolve()


def _file(ctx: _Ctx, entry: str, fld: str, v: Any) -> Path:
    p = _path(ctx, entry, fld, v)
    if p is None:
        raise ctx.fail(entry, fld, "required")
    if not p.is_file():
        raise ctx.fail(entry, fld, f"{p}: no such file")
    return p


def _port(ctx: _Ctx, entry: str, v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 65535:
        raise ctx.fail(entry, "port", f"expected a TCP port 1..65535, got {v!r}")
    return v


def _servicer(ctx: _Ctx, entry: str, fld: str, v: Any) -> str:
    if not isinstance(v, str):
        raise ctx.fail(entry, fld, f"expected a servicer id, got {v!r}")
    try:
        namespace(v)
    except ValueError as e:
        raise ctx.fail(entry, fld, str(e)) from None
    return v


def _servicers(ctx: _Ctx, entry: str, v: Any) -> tuple[str, ...] | None:
    if v is None or v == "all":
        return None
    if not isinstance(v, list) or not v:
        raise ctx.fail(entry, "servicers", f"expected `all` or a list of servicer ids, got {v!r}")
    return tuple(_servicer(ctx, entry, f"servicers[{i}]", s) for i, s in enumerate(v))


def _shaping(ctx: _Ctx, entry: str, fld: str, v: Any) -> str | None:
    """`latency`/`rate` as `oos link` takes them: a number or `UP,DOWN`."""
    if v is None:
        return None
    text = ",".join(str(x) for x in v) if isinstance(v, list) else str(v)
    parts = text.split(",")
    try:
        if len(parts) > 2 or any(float(x) < 0 for x in parts):
            raise ValueError
    except ValueError:
        raise ctx.fail(entry, fld, f"expected a number or [uplink, downlink], got {v!r}") from None
    return text


def _node(ctx: _Ctx, host: str, i: int, raw: Any, default_tls: Path | None) -> Node:
    entry = f"hosts.{host}[{i}]"
    if not isinstance(raw, dict):
        raise ctx.fail(entry, None, f"expected a mapping with a kind, got {raw!r}")
    kind = raw.get("kind")
    if kind not in KINDS:
        raise ctx.fail(entry, "kind", f"expected one of {', '.join(KINDS)}, got {kind!r}")
    servicer = None
    if kind in ("executive", "arm"):
        servicer = _servicer(ctx, entry, "servicer", raw.get("servicer"))
    default = {"executive": f"{servicer}-exec", "arm": f"{servicer}-arm"}.get(kind, kind)
    name = _label(ctx, entry, "name", raw.get("name", default))
    entry = f"{entry} ({kind} {name})"
    unknown = set(raw) - _COMMON - _FIELDS[kind]
    if unknown:
        raise ctx.fail(entry, sorted(unknown)[0], f"unknown field for a {kind}")
    extra = raw.get("args", [])
    if not isinstance(extra, list) or not all(isinstance(a, str) for a in extra):
        raise ctx.fail(entry, "args", f"expected a list of extra command-line words, got {extra!r}")
    tls = _path(ctx, entry, "tls", raw["tls"]) if "tls" in raw else default_tls
    fields: dict[str, Any] = {"args": tuple(extra), "tls": tls, "servicer": servicer}
    if kind in ("router", "link"):
        fields["port"] = _port(ctx, entry, raw.get("port"))
    if kind == "router":
        conn = raw.get("connect", [])
        if not isinstance(conn, list) or not all(isinstance(c, str) for c in conn):
            raise ctx.fail(
                entry, "connect", f"expected a list of router or link names, got {conn!r}"
            )
        fields["connect"] = tuple(conn)
    if kind in ("router", "ground", "recorder"):
        fields["servicers"] = _servicers(ctx, entry, raw.get("servicers"))
    if kind == "link":
        fields["target"] = raw.get("target")
        fields["latency"] = _shaping(ctx, entry, "latency", raw.get("latency"))
        fields["rate"] = _shaping(ctx, entry, "rate", raw.get("rate"))
        fields |= _schedule(ctx, entry, raw.get("schedule"))
    if kind in ("executive", "arm"):
        fields["scenario"] = _file(ctx, entry, "scenario", raw.get("scenario"))
    if kind == "arm":
        speed = raw.get("speed", 1.0)
        if isinstance(speed, bool) or not isinstance(speed, int | float) or speed < 0:
            raise ctx.fail(entry, "speed", f"expected a number >= 0, got {speed!r}")
        fields["speed"] = float(speed)
        if "faults" in raw:
            fields["faults"] = _file(ctx, entry, "faults", raw["faults"])
    if kind == "executive" and "step_timeout" in raw:
        st = raw["step_timeout"]
        if isinstance(st, bool) or not isinstance(st, int | float) or st <= 0:
            raise ctx.fail(entry, "step_timeout", f"expected seconds > 0, got {st!r}")
        fields["step_timeout"] = float(st)
    if kind == "recorder":
        f = raw.get("file", f"{name}.mcap")
        if not isinstance(f, str) or "/" in f or not f.endswith(".mcap"):
            raise ctx.fail(entry, "file", f"expected a file name ending in .mcap, got {f!r}")
        fields["file"] = f
    if kind in CLIENT_KINDS:
        r = raw.get("router")
        if r is not None and not isinstance(r, str):
            raise ctx.fail(entry, "router", f"expected a router name, got {r!r}")
        fields["router"] = r
    return Node(name=name, kind=kind, host=host, entry=entry, **fields)


def _schedule(ctx: _Ctx, entry: str, v: Any) -> dict[str, Any]:
    try:
        if v is None:
            return {"schedule": parse_schedule({}, entry), "schedule_doc": {}}
        if isinstance(v, str):
            p = _file(ctx, entry, "schedule", v)
            return {"schedule": load_schedule(p), "schedule_doc": str(p)}
        return {"schedule": parse_schedule(v, f"{ctx.path}: {entry}: schedule"), "schedule_doc": v}
    except ScheduleError as e:
        raise DeploymentError(str(e)) from None


def _check_links(ctx: _Ctx, dep: Deployment) -> None:
    """Names, references, ports and TLS across entries."""
    seen: dict[str, Node] = {}
    for n in dep.nodes:
        if n.name in seen:
            raise ctx.fail(n.entry, "name", f"{n.name!r} is also {seen[n.name].entry}")
        seen[n.name] = n
    by_kind = {k: {n.name: n for n in dep.of_kind(k)} for k in KINDS}
    routers, links = by_kind["router"], by_kind["link"]
    if not routers:
        raise ctx.fail("hosts", None, "no router: every node is a client of a router")
    execs: dict[str, Node] = {}
    for n in dep.of_kind("executive"):
        assert n.servicer is not None
        if n.servicer in execs:
            raise ctx.fail(
                n.entry, "servicer", f"{n.servicer} already has {execs[n.servicer].entry}"
            )
        execs[n.servicer] = n
    arms: dict[str, Node] = {}
    for n in dep.of_kind("arm"):
        assert n.servicer is not None
        if n.servicer not in execs:
            raise ctx.fail(n.entry, "servicer", f"no executive runs servicer {n.servicer}")
        if n.servicer in arms:
            raise ctx.fail(
                n.entry, "servicer", f"{n.servicer} already has {arms[n.servicer].entry}"
            )
        arms[n.servicer] = n
    for n in dep.nodes:
        for i, s in enumerate(n.servicers or ()):
            if s not in execs:
                raise ctx.fail(n.entry, f"servicers[{i}]", f"no executive runs servicer {s}")
    connected: dict[str, str] = {}
    for r in routers.values():
        for i, c in enumerate(r.connect):
            if c == r.name or (c not in routers and c not in links):
                raise ctx.fail(r.entry, f"connect[{i}]", f"{c!r} is no other router or link")
            if c in links:
                if c in connected:
                    raise ctx.fail(r.entry, f"connect[{i}]", f"link {c} is used by {connected[c]}")
                connected[c] = r.name
    for ln in links.values():
        if ln.target not in routers:
            raise ctx.fail(ln.entry, "target", f"expected the name of a router, got {ln.target!r}")
        if ln.name not in connected:
            raise ctx.fail(ln.entry, None, "no router connects to it (name it in a `connect`)")
        if connected[ln.name] == ln.target:
            raise ctx.fail(ln.entry, "target", "relays to the very router that connects to it")


def _with_router(ctx: _Ctx, dep: Deployment, n: Node) -> Node:
    """A client node with its router named (the one router of its host by default)."""
    if n.kind not in CLIENT_KINDS:
        return n
    routers = {r.name: r for r in dep.of_kind("router")}
    if n.router is None:
        here = [r for r in routers.values() if r.host == n.host]
        if len(here) != 1:
            raise ctx.fail(n.entry, "router", f"host {n.host} has {len(here)} routers: name one")
        return replace(n, router=here[0].name)
    if n.router not in routers:
        raise ctx.fail(n.entry, "router", f"no router called {n.router!r}")
    return n


def _check_ports(ctx: _Ctx, dep: Deployment) -> None:
    """Two listeners of one host cannot share a port."""
    for host in dep.hosts:
        ports: dict[int, Node] = {}
        for n in dep.on(host):
            if n.port is not None:
                if n.port in ports:
                    raise ctx.fail(n.entry, "port", f"{n.port} is also {ports[n.port].entry}")
                ports[n.port] = n


def _check_tls(ctx: _Ctx, dep: Deployment) -> None:
    """A node's TLS directory must hold its certificate; a router with TLS must be reached
    only by routers with TLS (nodes take no --tls yet)."""
    from oos.security.certs import check_node_name, node_paths

    for n in dep.nodes:
        if n.tls is None:
            continue
        try:
            check_node_name(n.name)
        except ValueError as e:
            raise ctx.fail(n.entry, "tls", str(e)) from None
        paths = node_paths(n.tls, n.name)
        for p in (paths.ca, paths.certificate, paths.private_key):
            if not p.is_file():
                raise ctx.fail(
                    n.entry,
                    "tls",
                    f"{p}: missing (make it: oos keys certs --out {n.tls} --node {n.name})",
                )
    for n in dep.nodes:
        r = dep.node(n.router) if n.kind in CLIENT_KINDS and n.router else None
        if r is not None and r.tls is not None:
            raise ctx.fail(
                n.entry,
                "router",
                f"router {r.name} speaks TLS only and a {n.kind} takes no "
                "TLS yet: give TLS to routers that only other routers reach",
            )
        if n.kind == "router":
            for c in n.connect:
                far = dep.node(c)
                far_router = dep.node(far.target) if far.kind == "link" and far.target else far
                if (far_router.tls is None) != (n.tls is None):
                    raise ctx.fail(
                        n.entry,
                        "tls",
                        f"it and router {far_router.name} (through {c}) must "
                        "both have TLS or neither",
                    )
