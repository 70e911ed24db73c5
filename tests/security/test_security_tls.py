"""Certificates, and real Zenoh sessions on loopback with mutual TLS and access control.

Sessions run in this process on free ports. Every wait polls with a timeout; a negative
("gets nothing") is asserted only after the positive case on the same node worked, and
for access control only once the refused querier sees the queryable (matching status),
so that "no reply" can only mean "dropped by the access control".
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import pytest
import zenoh
from cryptography import x509
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID

from oos.msgs.session import session_config
from oos.security import SecretFileError, make_certs
from oos.security.transport import (
    NodeKind,
    Peers,
    access_control,
    apply_fragment,
    tls_endpoint,
    zenoh_security_config,
)

NS = "oos/tlstest"
PEERS = Peers(executive=["executive"], arms=["worker"], ground=["ground"])
TIMEOUT = 15.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def wait_for(cond: Callable[[], bool], what: str, timeout: float = TIMEOUT) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def tls(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """Our CA with four nodes (one, mallory, with a name no rule grants), and another CA."""
    ours, theirs = tmp_path_factory.mktemp("tls-ours"), tmp_path_factory.mktemp("tls-theirs")
    make_certs(ours, ["executive", "ground", "worker", "mallory"])
    make_certs(theirs, ["ground", "executive"])
    return ours, theirs


@pytest.fixture
def sessions() -> Iterator[Callable[..., zenoh.Session]]:
    """`open_session(tls_dir, node, kind, listen=..., connect=...)`, all closed at the end."""
    with ExitStack() as stack:

        def open_session(
            tls_dir: Path,
            node: str,
            kind: NodeKind,
            listen: tuple[str, ...] = (),
            connect: tuple[str, ...] = (),
        ) -> zenoh.Session:
            conf = session_config(connect=connect, listen=listen, lease_ms=1000)
            apply_fragment(conf, zenoh_security_config(tls_dir, node, kind, PEERS))
            session = zenoh.open(conf)
            stack.callback(session.close)
            return session

        yield open_session


def _peers(session: zenoh.Session) -> list[object]:
    return list(session.info.peers_zid())


def _matching(querier: zenoh.Querier) -> bool:
    """Whether the querier sees a queryable (the stub types the status as a bool; it is an
    object with `.matching` at run time)."""
    status: Any = querier.matching_status
    return bool(status.matching)


def _replies(session: zenoh.Session, key: str, timeout: float = 1.0) -> list[bytes]:
    return [r.ok.payload.to_bytes() for r in session.get(key, timeout=timeout) if r.ok]


def test_node_certificates_name_the_node_and_chain_to_the_ca(tls: tuple[Path, Path]) -> None:
    ours, _ = tls
    ca = x509.load_pem_x509_certificate((ours / "ca.pem").read_bytes())
    cert = x509.load_pem_x509_certificate((ours / "worker.pem").read_bytes())
    assert cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == "worker"
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert san.get_values_for_type(x509.DNSName) == ["worker", "localhost"]
    assert [str(ip) for ip in san.get_values_for_type(x509.IPAddress)] == ["127.0.0.1"]
    public = ca.public_key()
    assert isinstance(public, ec.EllipticCurvePublicKey)
    cert.verify_directly_issued_by(ca)
    for key in ("ca.key", "worker.key"):
        assert (ours / key).stat().st_mode & 0o777 == 0o600


def test_make_certs_reuses_its_ca_and_never_overwrites_a_node(tmp_path: Path) -> None:
    make_certs(tmp_path, ["executive"])
    ca = (tmp_path / "ca.pem").read_bytes()
    make_certs(tmp_path, ["worker2"])
    assert (tmp_path / "ca.pem").read_bytes() == ca
    x509.load_pem_x509_certificate(
        (tmp_path / "worker2.pem").read_bytes()
    ).verify_directly_issued_by(x509.load_pem_x509_certificate(ca))
    with pytest.raises(SecretFileError, match="already has a key"):
        make_certs(tmp_path, ["executive"])
    with pytest.raises(ValueError, match="one DNS label"):
        make_certs(tmp_path, ["Bad_Name"])


def test_a_world_readable_node_key_is_refused(tmp_path: Path) -> None:
    make_certs(tmp_path, ["ground"])
    (tmp_path / "ground.key").chmod(0o644)
    with pytest.raises(SecretFileError, match=r"ground\.key: key file is accessible"):
        zenoh_security_config(tmp_path, "ground", "ground", PEERS)


def test_a_good_certificate_connects_and_one_from_another_ca_does_not(
    tls: tuple[Path, Path], sessions: Callable[..., zenoh.Session]
) -> None:
    ours, theirs = tls
    port = free_port()
    executive = sessions(ours, "executive", "executive", listen=(f"tls/127.0.0.1:{port}",))
    ground = sessions(ours, "ground", "ground", connect=(f"tls/localhost:{port}",))
    got: list[bytes] = []
    ground.declare_subscriber(f"{NS}/tm/status", lambda s: got.append(s.payload.to_bytes()))

    def delivered() -> bool:
        executive.put(f"{NS}/tm/status", b"status")
        return bool(got)

    wait_for(delivered, "the ground to get a status sample over mutual TLS")

    rogue = sessions(theirs, "ground", "ground", connect=(f"tls/localhost:{port}",))
    stolen: list[bytes] = []
    rogue.declare_subscriber(f"{NS}/tm/status", lambda s: stolen.append(s.payload.to_bytes()))
    end = time.monotonic() + 3.0  # several connect retries (period 100..500 ms)
    while time.monotonic() < end:
        executive.put(f"{NS}/tm/status", b"status")
        time.sleep(0.1)
    assert stolen == []
    assert _peers(rogue) == []
    assert len(_peers(executive)) == 1  # the good ground only


def test_only_the_executive_may_query_the_arm(
    tls: tuple[Path, Path], sessions: Callable[..., zenoh.Session]
) -> None:
    """A good certificate with the wrong common name connects, and its commands are dropped."""
    ours, _ = tls
    port = free_port()
    arm = sessions(ours, "worker", "arm", listen=(f"tls/127.0.0.1:{port}",))
    commands: list[str] = []

    def serve(query: zenoh.Query) -> None:
        commands.append(str(query.key_expr))
        query.reply(query.key_expr, b"ack")

    arm.declare_queryable(f"{NS}/arm/worker/cmd", serve)
    executive = sessions(ours, "executive", "executive", connect=(f"tls/localhost:{port}",))
    wait_for(lambda: _replies(executive, f"{NS}/arm/worker/cmd") == [b"ack"], "the arm's Ack")

    mallory = sessions(ours, "mallory", "executive", connect=(f"tls/localhost:{port}",))
    querier = mallory.declare_querier(f"{NS}/arm/worker/cmd")
    wait_for(lambda: _matching(querier), "mallory to see the arm's queryable")
    assert _peers(mallory) != []  # connected: the CA signed its certificate
    served = len(commands)
    for key in (f"{NS}/arm/worker/cmd", f"{NS}/arm/*/cmd", f"{NS}/**", "**"):
        assert _replies(mallory, key) == [], key
    assert len(commands) == served  # the queries never reached the arm's callback
    assert _replies(executive, f"{NS}/arm/worker/cmd") == [b"ack"]


def test_only_ground_certificates_may_query_the_executive(
    tls: tuple[Path, Path], sessions: Callable[..., zenoh.Session]
) -> None:
    ours, _ = tls
    port = free_port()
    executive = sessions(ours, "executive", "executive", listen=(f"tls/127.0.0.1:{port}",))
    executive.declare_queryable(f"{NS}/tc", lambda q: q.reply(q.key_expr, b"ack"))
    ground = sessions(ours, "ground", "ground", connect=(f"tls/127.0.0.1:{port}",))
    wait_for(lambda: _replies(ground, f"{NS}/tc") == [b"ack"], "the executive's Ack")
    arm = sessions(ours, "worker", "arm", connect=(f"tls/127.0.0.1:{port}",))
    querier = arm.declare_querier(f"{NS}/tc")
    wait_for(lambda: _matching(querier), "the arm to see the tc queryable")
    assert _replies(arm, f"{NS}/tc") == []


def test_the_access_control_block_has_the_zenoh_shape() -> None:
    acl = access_control("executive", PEERS)
    assert acl["enabled"] is True and acl["default_permission"] == "allow"
    subjects = {s["id"]: s.get("cert_common_names") for s in acl["subjects"]}
    assert subjects == {
        "anyone": None,
        "arm-nodes": ["worker"],
        "ground-nodes": ["ground"],
    }
    rules = {r["id"]: (r["permission"], r["messages"]) for r in acl["rules"]}
    assert rules["deny-anyone"] == (
        "deny",
        ["declare_queryable", "delete", "put", "query", "reply"],
    )
    assert rules["allow-ground-nodes"] == ("allow", ["query"])
    assert all(r["key_exprs"] == ["**"] and r["flows"] == ["ingress"] for r in acl["rules"])
    assert tls_endpoint("tcp/127.0.0.1:7447") == "tls/127.0.0.1:7447"
