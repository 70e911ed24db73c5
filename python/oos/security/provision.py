"""Every key and certificate one servicer's nodes need, made in one directory.

    creds = make_credentials(Path("out/demo/keys"))
    oos exec   --keys creds.ground_keys --arm-key creds.onboard_key --tls creds.tls ...
    oos sim    --keys creds.onboard_keys --tls creds.tls ...
    oos ground --key creds.operator_key --tls creds.tls ...

The layout (all key files mode 0600):

    ground/operator.key.json    SPI 1, role operator: goals, pause, resume, abort
    ground/observer.key.json    SPI 2, role observer: status, fetch-log
    onboard/arm.key.json        SPI 101, role onboard: the executive's arm commands
    tls/                        a CA and one certificate per node (`certs.make_certs`)

`ground/` is what the executive accepts telecommands with; `onboard/` is what the arm
accepts commands with. In the lab both sides read the one directory; on a mission each side
gets its own copy of the files it holds. What `oos demo`, the tests and the benches use.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from oos.msgs.names import GROUND_NODE, WORKER_ARM
from oos.security.certs import make_certs
from oos.security.keys import new_key_file
from oos.security.roles import Role

__all__ = [
    "OBSERVER_SPI",
    "ONBOARD_SPI",
    "OPERATOR_SPI",
    "Credentials",
    "NodeCommand",
    "make_credentials",
]

OPERATOR_SPI = 1
OBSERVER_SPI = 2
ONBOARD_SPI = 101
EXECUTIVE_CERT = "executive"
"""The executive's certificate name (its TLS common name)."""

NodeCommand = Literal["exec", "sim", "ground"]
"""The `oos` commands that take credentials."""


@dataclass(frozen=True)
class Credentials:
    """Where the files of `make_credentials` are."""

    root: Path

    @property
    def ground_keys(self) -> Path:
        """The SAs ground stations sign telecommands with (the executive accepts these)."""
        return self.root / "ground"

    @property
    def operator_key(self) -> Path:
        return self.ground_keys / "operator.key.json"

    @property
    def observer_key(self) -> Path:
        return self.ground_keys / "observer.key.json"

    @property
    def onboard_keys(self) -> Path:
        """The SAs the executive signs arm commands with (the arm accepts these)."""
        return self.root / "onboard"

    @property
    def onboard_key(self) -> Path:
        return self.onboard_keys / "arm.key.json"

    @property
    def tls(self) -> Path:
        """The TLS directory: `ca.pem` and `<node>.pem`/`<node>.key` per node."""
        return self.root / "tls"

    def node_flags(self, command: NodeCommand, tls: bool = False) -> list[str]:
        """The command-line flags that give `oos COMMAND` its credentials from this folder.

        The one place that knows which node reads which file: `oos demo`, `oos deploy`, the
        tests and the benches all start nodes with these. `tls` adds `--tls` (mutual TLS;
        the node turns its `tcp/` endpoints into `tls/` ones).
        """
        flags: dict[str, list[str]] = {
            "exec": ["--keys", str(self.ground_keys), "--arm-key", str(self.onboard_key)],
            "sim": ["--keys", str(self.onboard_keys)],
            "ground": ["--key", str(self.operator_key)],
        }
        tls_flags = ["--tls", str(self.tls)] if tls else []
        return [*flags[command], *tls_flags]


def make_credentials(
    root: Path, nodes: Sequence[str] = (EXECUTIVE_CERT, GROUND_NODE, WORKER_ARM)
) -> Credentials:
    """Make the keys and certificates of one servicer under `root` (refuses to overwrite).

    `nodes` are the certificate names; the default covers the executive, one ground
    station and the arm. Add more (`oos keys certs --out root/tls --node NAME`) later.
    """
    creds = Credentials(Path(root))
    for d in (creds.ground_keys, creds.onboard_keys):
        d.mkdir(parents=True, exist_ok=True)
    new_key_file(creds.operator_key, OPERATOR_SPI, Role.OPERATOR, label="ground-operator")
    new_key_file(creds.observer_key, OBSERVER_SPI, Role.OBSERVER, label="ground-observer")
    new_key_file(creds.onboard_key, ONBOARD_SPI, Role.ONBOARD, label="executive-arm-link")
    make_certs(creds.tls, nodes)
    return creds
