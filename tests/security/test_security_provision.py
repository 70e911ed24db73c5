"""make_credentials: the one directory of keys and certificates a servicer's nodes read."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest

from oos.security import load_key_files
from oos.security.certs import node_paths
from oos.security.files import SecretFileError
from oos.security.provision import ONBOARD_SPI, OPERATOR_SPI, make_credentials
from oos.security.roles import Role


def test_layout_roles_and_modes(tmp_path: Path) -> None:
    creds = make_credentials(tmp_path / "keys")
    ground = load_key_files([creds.ground_keys])
    onboard = load_key_files([creds.onboard_keys])
    assert {sa.role for sa in ground.values()} == {Role.OPERATOR, Role.OBSERVER}
    assert ground[OPERATOR_SPI].role is Role.OPERATOR
    assert list(onboard) == [ONBOARD_SPI] and onboard[ONBOARD_SPI].role is Role.ONBOARD
    for f in (creds.operator_key, creds.observer_key, creds.onboard_key):
        assert stat.S_IMODE(f.stat().st_mode) == 0o600
    for node in ("executive", "ground", "worker"):
        assert node_paths(creds.tls, node).certificate.is_file()


def test_refuses_to_overwrite(tmp_path: Path) -> None:
    make_credentials(tmp_path / "keys")
    with pytest.raises((SecretFileError, FileExistsError)):
        make_credentials(tmp_path / "keys")
