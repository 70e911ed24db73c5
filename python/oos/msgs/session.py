"""Zenoh session settings shared by every oos node (the zenoh-python examples' pattern).

Every Zenoh node (`oos exec`, `oos sim`, `oos ground`, `oos record`, `oos replay`, `oos demo`'s
ground station) takes the same flags from `add_session_arguments`: `--servicer` (the key
namespace `oos/<id>`), `--connect` and `--listen` (Zenoh endpoints such as
`tcp/127.0.0.1:7447`), `--mode` (`peer`, the default, or `client` of one Zenoh router:
`oos router`), `--lease-ms` and `--zenoh-config`. It opens its session with
`zenoh.open(config_from_args(args))` inside a `with` block, and builds its keys under
`namespace_from_args(args)`. `oos link` is no Zenoh node but a TCP relay: its `--listen`
takes `[HOST:]PORT` (it relays TLS as well, byte for byte).

`--tls DIR` (a directory of `oos keys certs`) turns on Zenoh's own transport security
(`oos.security.transport`): TLS only, every `tcp/` endpoint given becoming a `tls/` one,
mutual authentication with the CA of DIR, and access control by the certificate name of each
neighbour. The node presents `DIR/<name>.pem`: by default the name of its kind of node
(`oos exec`: `executive`; `oos sim`: its arm, `worker`; `oos ground`, `record`, `replay`:
`ground`), or `--tls-name NAME`. The access-control table knows the neighbours' names as
`executive`, `worker` and `ground`; `--tls-peer KIND:NAME` adds one (another ground
station, an `oos router` between nodes: with a router the neighbour is the router).
`oos router --tls` takes the same settings, without access control (`TlsOptions`).

Defaults: peer mode (a client talks only through the router it connects to), multicast
scouting and gossip off, so a node talks only to the endpoints it is given (the link
simulator depends on that: the ground must not find the onboard side behind its back), and
a lease of 2 s with 4 keep-alives per lease. The lease is how long a silent peer counts as
alive: a peer stopped for longer (a starved process) loses its session and the queries it
had open. Measured with an executive stopped (SIGSTOP) for a while every 4 s under a ground
station's stream of telecommands: a 1 s lease lost 21 of 400 telecommands to 1.2 s stops, a
2 s lease none to 1.5 s stops, a 3 s lease none to 2.2 s stops; with 16 busy processes on 2
cores (stalls of at most 0.2 s) no lease lost any. 2 s survives stalls seven times the
longest a CPU-starved process showed, and still notices a crashed peer within 2 s
(`make soak` keeps it so: tests/executive/node/test_exec_presence_soak.py).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import zenoh

from oos.msgs.keys import namespace
from oos.msgs.names import GROUND_NODE, WORKER_ARM

DEFAULT_LEASE_MS = 2000
MODES = ("peer", "client")
"""The modes a node may take; `oos router` opens its session in `"router"` mode."""

NodeKind = Literal["executive", "arm", "ground"]
"""The kinds of node in the access-control table (`oos.security.transport`)."""
TLS_NAMES: dict[str, str] = {"executive": "executive", "arm": WORKER_ARM, "ground": GROUND_NODE}
"""The certificate name each kind of node presents unless told `--tls-name`."""


@dataclass(frozen=True)
class TlsOptions:
    """Mutual TLS for one session: the directory of `oos keys certs`, the certificate
    name to present, and (None for `oos router`) the kind of node for access control, with
    extra neighbour names by kind (`--tls-peer`)."""

    directory: Path
    name: str
    kind: NodeKind | None
    extra_peers: tuple[tuple[NodeKind, str], ...] = field(default=())

    def fragment(self) -> dict[str, object]:
        """The config keys -> values that make a session TLS-only (and access-controlled)."""
        from oos.security.transport import Peers, tls_settings, zenoh_security_config

        if self.kind is None:
            return {
                "transport/link/protocols": ["tls"],
                "transport/link/tls": tls_settings(self.directory, self.name),
            }
        names = {k: [n] for k, n in TLS_NAMES.items()}
        names[self.kind].append(self.name)
        for kind, name in self.extra_peers:
            names[kind].append(name)
        peers = Peers(executive=names["executive"], arms=names["arm"], ground=names["ground"])
        return zenoh_security_config(self.directory, self.name, self.kind, peers)


def add_session_arguments(parser: argparse.ArgumentParser, kind: NodeKind = "ground") -> None:
    """Adds the shared flags to a node's argument parser; `kind` is what the node is to the
    access control of `--tls` (and names its default certificate)."""
    parser.set_defaults(tls_kind=kind)
    g = parser.add_argument_group("zenoh session")
    g.add_argument(
        "--servicer",
        default="servicer1",
        metavar="ID",
        help="servicer id: every key lives under oos/<ID> (default: %(default)s)",
    )
    g.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    g.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on (repeatable)",
    )
    g.add_argument(
        "--mode",
        choices=MODES,
        default="peer",
        help="peer (default): talk to the endpoints given; client: of the one Zenoh router "
        "that --connect names (oos router)",
    )
    g.add_argument(
        "--lease-ms",
        type=int,
        default=DEFAULT_LEASE_MS,
        help="transport lease: how long a silent peer counts as alive (default: %(default)s)",
    )
    g.add_argument(
        "--zenoh-config",
        default=None,
        metavar="FILE",
        help="a zenoh JSON5 config file to start from",
    )
    g.add_argument(
        "--tls",
        type=Path,
        default=None,
        metavar="DIR",
        help="mutual TLS with the CA and certificates of DIR (oos keys certs): tcp/ "
        "endpoints become tls/ ones, and neighbours are checked by certificate name",
    )
    g.add_argument(
        "--tls-name",
        default=TLS_NAMES[kind],
        metavar="NAME",
        help="the certificate this node presents, DIR/NAME.pem (default: %(default)s)",
    )
    g.add_argument(
        "--tls-peer",
        action="append",
        default=[],
        type=_tls_peer,
        metavar="KIND:NAME",
        help="one more neighbour certificate name for access control, KIND one of "
        "executive, arm, ground (repeatable)",
    )


def _tls_peer(text: str) -> tuple[NodeKind, str]:
    kind, sep, name = text.partition(":")
    if not sep or kind not in TLS_NAMES or not name:
        raise argparse.ArgumentTypeError(
            f"expected KIND:NAME with KIND one of executive, arm, ground, got {text!r}"
        )
    return kind, name  # type: ignore[return-value]


def session_config(
    connect: Sequence[str] = (),
    listen: Sequence[str] = (),
    lease_ms: int = DEFAULT_LEASE_MS,
    config_file: str | None = None,
    mode: str = "peer",
    tls: TlsOptions | None = None,
) -> zenoh.Config:
    """A config (peer mode unless said: `client`, or `router` for `oos router`) talking only
    to the given endpoints; with `tls`, only over mutual TLS (`tcp/` endpoints turned into
    `tls/` ones)."""
    if mode not in (*MODES, "router"):
        raise ValueError(f"zenoh mode: expected peer, client or router, got {mode!r}")
    fragment = tls.fragment() if tls is not None else {}  # raises first: a missing file
    if tls is not None:
        connect, listen = [_tls(e) for e in connect], [_tls(e) for e in listen]
    conf = zenoh.Config.from_file(config_file) if config_file else zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    conf.insert_json5("transport/link/tx/lease", str(lease_ms))
    conf.insert_json5("transport/link/tx/keep_alive", "4")
    # Keep retrying a configured endpoint (a node may start before its peer, a contact window
    # may open), quickly: the default back-off grows to seconds and blurs a window's start.
    conf.insert_json5("connect/timeout_ms", "-1")
    conf.insert_json5(
        "connect/retry",
        '{"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}',
    )
    conf.insert_json5("connect/exit_on_failure", "false")
    for key, value in fragment.items():
        conf.insert_json5(key, json.dumps(value))
    return conf


def _tls(endpoint: str) -> str:
    from oos.security.transport import tls_endpoint

    return tls_endpoint(endpoint)


def tls_from_args(args: argparse.Namespace) -> TlsOptions | None:
    """The `--tls` settings of a node started with the shared flags (None without)."""
    if getattr(args, "tls", None) is None:
        return None
    kind: NodeKind = getattr(args, "tls_kind", "ground")
    peers = tuple(getattr(args, "tls_peer", ()))
    return TlsOptions(Path(args.tls), args.tls_name, kind, peers)


def config_from_args(args: argparse.Namespace) -> zenoh.Config:
    """The session config for a node started with the shared flags."""
    mode = getattr(args, "mode", "peer")
    return session_config(
        args.connect, args.listen, args.lease_ms, args.zenoh_config, mode, tls_from_args(args)
    )


def namespace_from_args(args: argparse.Namespace) -> str:
    """`oos/<servicer id>` from the shared flags."""
    return namespace(args.servicer)
