"""Shared fixtures: paths to the repository's data, and one set of credentials."""

from pathlib import Path

import pytest

from oos.security.provision import Credentials, make_credentials

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def credentials(tmp_path_factory: pytest.TempPathFactory) -> Credentials:
    """One servicer's keys and certificates for the whole test session (every node the tests
    start takes its flags from `credentials.node_flags(...)`)."""
    return make_credentials(tmp_path_factory.mktemp("credentials") / "keys")
