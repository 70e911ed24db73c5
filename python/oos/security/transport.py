"""Zenoh's own transport security: mutual TLS and access control by certificate name.

    fragment = zenoh_security_config(Path("out/tls"), "executive", "executive", peers)
    apply_fragment(conf, fragment)          # conf: a zenoh.Config from msgs.session

The fragment (zenoh 1.x configuration keys) makes a session:

- speak TLS only (`transport/link/protocols: ["tls"]`), with mutual authentication
  (`transport/link/tls/enable_mtls`): a peer whose certificate is not signed by the CA in
  the TLS directory cannot open a session, in either direction;
- verify the listener's host name on connect (the certificates of `certs.make_certs` name
  `localhost` and 127.0.0.1 besides the node);
- filter what each neighbour may send it (`access_control`), by the common name of the
  neighbour's certificate (`cert_common_names`), on `**` so that a wildcard query such as
  `oos/**` cannot slip past a rule written for one key.

What each kind of node accepts, ingress, from its direct neighbours (everything else, such
as liveliness and subscriptions, is allowed to every holder of a certificate of the CA):

| node        | query         | put / delete | reply     | declare_queryable |
|-------------|---------------|--------------|-----------|-------------------|
| `executive` | ground        | arms         | arms      | arms              |
| `arm`       | executive     | executive    | executive | executive         |
| `ground`    | nobody        | executive    | executive | executive         |

So only the executive may query `arm/*/cmd` (or anything of an arm), only ground
certificates may query `tc` (and `exec/*`), only the executive's `tm/*` reach a ground
station, and only arms may feed the executive feedback. A message refused is dropped
silently by Zenoh: a refused query gets no reply, only the querier's timeout.

Access control sees the neighbour on the link, not the origin of a message: with a Zenoh
router in between, the subject is the router's certificate. oos nodes connect to each
other directly (peer mode, no scouting; the link simulator relays bytes, not messages).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Protocol

from oos.security.certs import check_node_name, node_paths
from oos.security.files import SecretFileError, check_private

__all__ = [
    "NodeKind",
    "Peers",
    "access_control",
    "apply_fragment",
    "tls_endpoint",
    "tls_settings",
    "zenoh_security_config",
]

NodeKind = Literal["executive", "arm", "ground"]

_PeerKind = Literal["executive", "arm", "ground"]
_PEER_KINDS: tuple[_PeerKind, ...] = ("executive", "arm", "ground")

_RESTRICTED: Mapping[str, Mapping[str, frozenset[_PeerKind]]] = {
    "executive": {
        "query": frozenset({"ground"}),
        "put": frozenset({"arm"}),
        "delete": frozenset({"arm"}),
        "reply": frozenset({"arm"}),
        "declare_queryable": frozenset({"arm"}),
    },
    "arm": {
        m: frozenset({"executive"})
        for m in ("query", "put", "delete", "reply", "declare_queryable")
    },
    "ground": {
        "query": frozenset(),
        "put": frozenset({"executive"}),
        "delete": frozenset({"executive"}),
        "reply": frozenset({"executive"}),
        "declare_queryable": frozenset({"executive"}),
    },
}
"""Per kind of node: message type -> the kinds of neighbour allowed to send it."""


@dataclass(frozen=True)
class Peers:
    """The certificate common names of each kind of node in one deployment."""

    executive: Sequence[str] = ("executive",)
    arms: Sequence[str] = ()
    ground: Sequence[str] = ("ground",)

    def names(self, kind: _PeerKind) -> list[str]:
        """The common names of one kind of node."""
        names = {"executive": self.executive, "arm": self.arms, "ground": self.ground}[kind]
        return [check_node_name(n) for n in names]


class _Config(Protocol):
    def insert_json5(self, key: str, value: str, /) -> None: ...


def tls_settings(tls_dir: Path, node: str) -> dict[str, Any]:
    """`transport/link/tls` for `node`: mutual TLS with the CA of `tls_dir`."""
    paths = node_paths(Path(tls_dir), check_node_name(node))
    for p in (paths.ca, paths.certificate, paths.private_key):
        if not p.is_file():
            raise SecretFileError(f"{p}: missing (make it with `oos keys certs`)")
    check_private(paths.private_key)
    return {
        "root_ca_certificate": str(paths.ca),
        "listen_private_key": str(paths.private_key),
        "listen_certificate": str(paths.certificate),
        "enable_mtls": True,
        "connect_private_key": str(paths.private_key),
        "connect_certificate": str(paths.certificate),
        "verify_name_on_connect": True,
        "close_link_on_expiration": True,
    }


def access_control(kind: NodeKind, peers: Peers) -> dict[str, Any]:
    """The `access_control` block for a node of `kind` (see the table above)."""
    restricted = _RESTRICTED[kind]
    subjects: list[dict[str, Any]] = [{"id": "anyone"}]
    rules: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []

    def add(subject: str, allowed: set[str], denied: set[str]) -> None:
        ids = []
        for permission, messages in (("allow", allowed), ("deny", denied)):
            if messages:
                rule_id = f"{permission}-{subject}"
                rules.append(
                    {
                        "id": rule_id,
                        "permission": permission,
                        "flows": ["ingress"],
                        "messages": sorted(messages),
                        "key_exprs": ["**"],
                    }
                )
                ids.append(rule_id)
        policies.append({"id": f"policy-{subject}", "rules": ids, "subjects": [subject]})

    add("anyone", set(), set(restricted))
    for peer_kind in _PEER_KINDS:
        names = peers.names(peer_kind)
        if not names:
            continue
        allowed = {m for m, who in restricted.items() if peer_kind in who}
        denied = set(restricted) - allowed
        if not allowed:
            continue  # such a neighbour is "anyone": denied every restricted message
        subject = f"{peer_kind}-nodes"
        subjects.append({"id": subject, "cert_common_names": sorted(set(names))})
        add(subject, allowed, denied)
    return {
        "enabled": True,
        "default_permission": "allow",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def zenoh_security_config(tls_dir: Path, node: str, kind: NodeKind, peers: Peers) -> dict[str, Any]:
    """Config keys -> values that turn a session into a TLS-only, access-controlled one."""
    return {
        "transport/link/protocols": ["tls"],
        "transport/link/tls": tls_settings(tls_dir, node),
        "access_control": access_control(kind, peers),
    }


def apply_fragment(conf: _Config, fragment: Mapping[str, Any]) -> None:
    """Insert every key of `fragment` into a `zenoh.Config`."""
    for key, value in fragment.items():
        conf.insert_json5(key, json.dumps(value))


def tls_endpoint(endpoint: str) -> str:
    """`tcp/HOST:PORT` -> `tls/HOST:PORT` (other endpoints unchanged)."""
    return "tls/" + endpoint.removeprefix("tcp/") if endpoint.startswith("tcp/") else endpoint
