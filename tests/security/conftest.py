"""Fixtures of the security tests: key files, a receiver database, signers, commands.

The suite runs in importlib mode, so helpers are fixtures, not imports. Keys are fresh
random key files in a temporary directory; signers run without the time floor (clock
None) so that sequence numbers are 1, 2, 3, ... and the tests read like the doc.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from oos.security import SecurityAssociationDB, Signer, new_key_file

NS = "oos/servicer1"

SignerFactory = Callable[[str], Signer]


@pytest.fixture
def key_dir(tmp_path: Path) -> Path:
    """A directory with an operator key (SPI 1) and an observer key (SPI 2)."""
    d = tmp_path / "keys"
    new_key_file(d / "operator.key.json", 1, "operator", label="ground-1")
    new_key_file(d / "observer.key.json", 2, "observer", label="watcher")
    new_key_file(d / "onboard.key.json", 3, "onboard", label="executive")
    return d


@pytest.fixture
def state_path(tmp_path: Path) -> Path:
    return tmp_path / "state" / "sa.sqlite"


@pytest.fixture
def sadb(key_dir: Path, state_path: Path) -> Iterator[SecurityAssociationDB]:
    """The receiver over `key_dir`, with the default window of 64."""
    with SecurityAssociationDB.from_files([key_dir], state_path) as db:
        yield db


@pytest.fixture
def signer(key_dir: Path, tmp_path: Path) -> Iterator[SignerFactory]:
    """`signer("operator")`: a signer for one of the keys of `key_dir`, counting from 1."""
    opened: list[Signer] = []

    def make(name: str) -> Signer:
        s = Signer.from_key_file(
            key_dir / f"{name}.key.json", tmp_path / "ground" / f"{name}.seq.sqlite", clock=None
        )
        opened.append(s)
        return s

    yield make
    for s in opened:
        s.close()


def tc(kind: str, cid: str = "c-1", **extra: Any) -> dict[str, Any]:
    command: dict[str, Any] = {"schema": "oos.tc/2", "kind": kind, "id": cid, "sender": None}
    command.update(extra)
    return command


@pytest.fixture
def command() -> Callable[..., dict[str, Any]]:
    """`command("abort", "c-3")`: an unsigned telecommand object."""
    return tc


@pytest.fixture
def goal() -> dict[str, Any]:
    """An unsigned goal with two placements."""
    return tc(
        "goal",
        "g-1",
        placements=[
            {"module": "M9", "cell": [9, 0, 0], "orientation": [0, 0, 90]},
            {"module": "M3", "cell": [-1, 2, 0], "orientation": [0, 0, 0]},
        ],
    )
