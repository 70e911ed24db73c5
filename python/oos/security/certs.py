"""A certificate authority and one certificate per node, for Zenoh's mutual TLS.

    make_certs(Path("out/tls"), ["executive", "ground", "worker"])

writes, in `out/tls/`:

    ca.pem              the CA certificate (every node trusts it: `root_ca_certificate`)
    ca.key              the CA private key (mode 0600; only needed to add nodes later)
    <node>.pem          the node's certificate, signed by the CA
    <node>.key          the node's private key (mode 0600)

Each node certificate has common name = the node name (what Zenoh's access control matches
as `cert_common_names`), and subject alternative names DNS:<node>, DNS:localhost and
IP:127.0.0.1, so that a peer can connect to `tls/localhost:PORT` or `tls/127.0.0.1:PORT`
with host-name verification on. Keys are ECDSA P-256 (supported by rustls, which Zenoh
uses). A certificate is valid for both TLS client and server use: Zenoh peers both listen
and connect.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from oos.security.files import SecretFileError, check_private, write_new_secret

__all__ = ["CertPaths", "make_certs", "node_paths"]

CA_NAME = "ca"
DEFAULT_DAYS = 365
_NODE = re.compile(r"^[a-z0-9]([a-z0-9-]{0,61}[a-z0-9])?$")


@dataclass(frozen=True)
class CertPaths:
    """Where one node's TLS files are."""

    ca: Path
    certificate: Path
    private_key: Path


def node_paths(tls_dir: Path, node: str) -> CertPaths:
    """The files of `node` in a directory written by `make_certs`."""
    tls_dir = Path(tls_dir)
    return CertPaths(tls_dir / f"{CA_NAME}.pem", tls_dir / f"{node}.pem", tls_dir / f"{node}.key")


def check_node_name(node: str) -> str:
    """A node name must be one DNS label: it is the common name and a DNS SAN."""
    if not _NODE.match(node) or node == CA_NAME:
        raise ValueError(f"node name {node!r}: expected one DNS label (a-z, 0-9, '-', not 'ca')")
    return node


def make_certs(
    tls_dir: Path,
    nodes: Iterable[str],
    days: int = DEFAULT_DAYS,
    now: dt.datetime | None = None,
) -> dict[str, CertPaths]:
    """Write a new CA and one key + certificate per node into `tls_dir`.

    Uses the CA already in `tls_dir` if there is one (so nodes can be added later); refuses
    to overwrite an existing node key. Returns the paths per node.
    """
    tls_dir = Path(tls_dir)
    names = [check_node_name(n) for n in nodes]
    if len(set(names)) != len(names):
        raise ValueError(f"node names must be distinct, got {names}")
    if days <= 0:
        raise ValueError(f"days: expected a positive number of days, got {days}")
    start = (now or dt.datetime.now(dt.UTC)) - dt.timedelta(minutes=5)
    ca_key, ca_cert = _load_or_make_ca(tls_dir, start, days)
    out: dict[str, CertPaths] = {}
    for name in names:
        paths = node_paths(tls_dir, name)
        if paths.private_key.exists() or paths.certificate.exists():
            raise SecretFileError(f"{paths.private_key}: node {name!r} already has a key")
        key = ec.generate_private_key(ec.SECP256R1())
        cert = _node_certificate(name, key.public_key(), ca_key, ca_cert, start, days)
        write_new_secret(paths.private_key, _private_pem(key))
        paths.certificate.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
        out[name] = paths
    return out


def _load_or_make_ca(
    tls_dir: Path, start: dt.datetime, days: int
) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    key_path, cert_path = tls_dir / f"{CA_NAME}.key", tls_dir / f"{CA_NAME}.pem"
    if key_path.exists() and cert_path.exists():
        check_private(key_path)
        loaded = serialization.load_pem_private_key(key_path.read_bytes(), password=None)
        if not isinstance(loaded, ec.EllipticCurvePrivateKey):
            raise SecretFileError(f"{key_path}: not an EC private key")
        return loaded, x509.load_pem_x509_certificate(cert_path.read_bytes())
    key = ec.generate_private_key(ec.SECP256R1())
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "oos CA")])
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(start + dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            _key_usage(signs_certificates=True),
            critical=True,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    write_new_secret(key_path, _private_pem(key))
    cert_path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    return key, cert


def _key_usage(signs_certificates: bool) -> x509.KeyUsage:
    """Digital signature for every certificate; certificate and CRL signing for the CA."""
    return x509.KeyUsage(
        digital_signature=True,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=signs_certificates,
        crl_sign=signs_certificates,
        encipher_only=False,
        decipher_only=False,
    )


def _node_certificate(
    name: str,
    public_key: ec.EllipticCurvePublicKey,
    ca_key: ec.EllipticCurvePrivateKey,
    ca_cert: x509.Certificate,
    start: dt.datetime,
    days: int,
) -> x509.Certificate:
    ca_ski = ca_cert.extensions.get_extension_for_class(x509.SubjectKeyIdentifier).value
    return (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
        .issuer_name(ca_cert.subject)
        .public_key(public_key)
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(start + dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.SubjectAlternativeName(
                [
                    x509.DNSName(name),
                    x509.DNSName("localhost"),
                    x509.IPAddress(ipaddress.IPv4Address("127.0.0.1")),
                ]
            ),
            critical=False,
        )
        .add_extension(
            _key_usage(signs_certificates=False),
            critical=True,
        )
        .add_extension(
            x509.ExtendedKeyUsage(
                [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
            ),
            critical=False,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(public_key), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_subject_key_identifier(ca_ski),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )


def _private_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )
