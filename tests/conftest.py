"""Shared fixtures: paths to the repository's data, one set of credentials, and the start of
real `oos` node processes (exec, sim) over Zenoh.

The suite runs in importlib mode, so the node helpers are fixtures, not imports:
`cache_env` (a workspace cache for the children), `nodes` (the children of one test,
stopped at its end), `client_sessions` (Zenoh sessions of one test, closed at its end) and
`launch` (how an executive or an arm is started, and whether a node is up).
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from oos import msgs
from oos.deploy.processes import Nodes, endpoint, running_nodes
from oos.ground.station import query_status
from oos.msgs import keys
from oos.msgs.session import TlsOptions, session_config
from oos.security import Signer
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


@pytest.fixture(scope="session")
def cache_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """OOS_CACHE_DIR with the LWR 4+ workspace model already built, for child processes."""
    from oos import kin_core
    from oos.data import ARMS
    from oos.kin_core import workspace

    cache = tmp_path_factory.mktemp("cache")
    workspace.load_or_build(kin_core.load_arm(ARMS / "lwr4.yaml"), cache / "workspace.sqlite")
    return {"OOS_CACHE_DIR": str(cache)}


@pytest.fixture
def nodes(tmp_path: Path) -> Iterator[Nodes]:
    """The node processes of one test, logging to `tmp_path/logs`, stopped at its end."""
    with running_nodes(tmp_path / "logs") as n:
        yield n


class ClientSessions:
    """Zenoh sessions a test opens to its nodes (as a ground station or an intruder)."""

    def __init__(self) -> None:
        self.opened: list[zenoh.Session] = []

    def open(self, port: int, lease_ms: int, tls: TlsOptions | None = None) -> zenoh.Session:
        """A session connecting to `port` on loopback (over TLS when `tls` is given)."""
        conf = session_config(connect=[endpoint(port)], lease_ms=lease_ms, tls=tls)
        session = zenoh.open(conf)
        self.opened.append(session)
        return session


@pytest.fixture
def client_sessions() -> Iterator[ClientSessions]:
    """Sessions opened by a test, closed at its end."""
    sessions = ClientSessions()
    yield sessions
    for s in sessions.opened:
        s.close()


class Launch:
    """Starts `oos exec` and `oos sim` children the same way in every test, and tells
    whether a node is up (its liveliness token, or the executive's view of its links)."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env

    def exec(
        self, nodes: Nodes, scenario: Path, port: int, *flags: str, lease_ms: int,
        name: str = "exec",
    ) -> subprocess.Popen[bytes]:  # fmt: skip
        """An executive listening on `port`, with the workspace cache of `cache_env`."""
        args = ["exec", "--scenario", str(scenario), "--listen", endpoint(port)]
        args += ["--lease-ms", str(lease_ms), *flags]
        return nodes.start(name, args, self.env)

    @staticmethod
    def sim(nodes: Nodes, scenario: Path, report: Path, *flags: str, lease_ms: int) -> Path:
        """An arm node at speed 0 writing `report` (its accepted commands); `report`."""
        args = ["sim", "--scenario", str(scenario), "--speed", "0", "--lease-ms", str(lease_ms)]
        nodes.start("sim", [*args, "--report", str(report), *flags])
        return report

    @staticmethod
    def alive(session: zenoh.Session, node: str, ns: str) -> bool:
        """Whether `node` of namespace `ns` holds its liveliness token, seen from `session`."""
        got = session.liveliness().get(keys.alive(node, ns), timeout=1.0)
        return any(r.ok is not None for r in got)

    @staticmethod
    def status(session: zenoh.Session, ns: str, signer: Signer) -> msgs.Status | None:
        """The executive's status, or None while it does not answer."""
        try:
            return query_status(session, ns, timeout=2, signer=signer)
        except Exception:
            return None

    @classmethod
    def arm_up(cls, session: zenoh.Session, ns: str, signer: Signer) -> bool:
        """Whether the executive reports its link to the arm UP."""
        st = cls.status(session, ns, signer)
        return st is not None and st.links.get(msgs.ARM_NODE) == msgs.LinkState.UP

    @staticmethod
    def tails(nodes: Nodes) -> str:
        """The tail of every node's log, for a failure message."""
        return "\n".join(f"== {n}\n{nodes.log(n)[-2000:]}" for n in ("exec", "sim", "link"))


@pytest.fixture
def launch(cache_env: dict[str, str]) -> Launch:
    """How the tests start node processes (see `Launch`)."""
    return Launch(cache_env)
