"""Authenticated commands, roles, anti-replay and transport security (docs/security.md).

The model is CCSDS SDLS: a security association (SA) per link, named on the wire by its
SPI, with a key, an algorithm, a role and an anti-replay sequence number with a window.

- `canonical`: the one canonical byte form of a command and the MAC over it.
- `keys`: SAs and key files (0600, never overwritten, listed without the key).
- `roles`: which actions each role (`operator`, `observer`, `onboard`) grants.
- `window`: the anti-replay window (64-bit numbers, bitmap, rollover refused).
- `verdict`: the verdict type and the stateless checks (canonical form, `auth` shape).
- `checks`: `verify_signed`, the order of the checks (SPI, MAC, window, role), once.
- `sadb`: the receiver, `SecurityAssociationDB.verify` (SPI, MAC, window, role).
- `signer`: the sender, `Signer` (persists each number before use) and pure `sign`.
- `certs`: a CA and node certificates for Zenoh mutual TLS.
- `transport`: the Zenoh config fragment for mutual TLS and access control.
"""

from oos.security.canonical import canonical_bytes, compute_mac, mac_input
from oos.security.certs import make_certs
from oos.security.files import SecretFileError
from oos.security.keys import (
    SecurityAssociation,
    list_keys,
    load_key_file,
    load_key_files,
    new_key_file,
)
from oos.security.roles import Role, action_of
from oos.security.sadb import SecurityAssociationDB
from oos.security.signer import SequenceExhausted, Signer, as_object, sign
from oos.security.transport import Peers, apply_fragment, zenoh_security_config
from oos.security.verdict import Verdict
from oos.security.window import SEQ_MAX, ReplayWindow

__all__ = [
    "SEQ_MAX",
    "Peers",
    "ReplayWindow",
    "Role",
    "SecretFileError",
    "SecurityAssociation",
    "SecurityAssociationDB",
    "SequenceExhausted",
    "Signer",
    "Verdict",
    "action_of",
    "apply_fragment",
    "as_object",
    "canonical_bytes",
    "compute_mac",
    "list_keys",
    "load_key_file",
    "load_key_files",
    "mac_input",
    "make_certs",
    "new_key_file",
    "sign",
    "zenoh_security_config",
]
