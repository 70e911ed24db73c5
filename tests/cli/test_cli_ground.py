"""`oos ground status` as a query to a real `oos exec` process (signed, and refused when it
is not), and the Foxglove port error."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest
import zenoh

from oos.cli.exit_codes import ExitCode
from oos.cli.main import main
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.security.provision import Credentials

NS = keys.DEFAULT_NS
LEASE = "500"


def _alive(session: zenoh.Session, node: str) -> bool:
    replies = session.liveliness().get(keys.alive(node, NS), timeout=1.0)
    return any(r.ok is not None for r in replies)


def test_status_of_an_idle_executive(
    tmp_path: Path,
    cache_env: dict[str, str],
    credentials: Credentials,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """No ground token, no telemetry subscription: the executive answers the query, signed
    by an observer; unsigned, it is refused UNAUTHENTICATED (exit 2, one error line)."""
    port = free_port()
    scenario = SCENARIOS / "stack-10-move-1.yaml"
    flags = ["--connect", endpoint(port), "--lease-ms", LEASE]
    with running_nodes(tmp_path / "logs") as nodes:
        args = [
            "exec",
            "--scenario",
            str(scenario),
            "--listen",
            endpoint(port),
            "--lease-ms",
            LEASE,
            "--windows",
            str(tmp_path / "windows.sqlite"),
            *credentials.node_flags("exec"),
        ]
        nodes.start("exec", args, cache_env)
        with zenoh.open(session_config(connect=[endpoint(port)], lease_ms=500)) as probe:
            up = wait_for(lambda: _alive(probe, "executive"), 60)
        assert up, nodes.log("exec")
        capsys.readouterr()
        observer = ["--key", str(credentials.observer_key)]
        code = main(["ground", "status", "--timeout", "10", *flags, *observer])
        out, err = capsys.readouterr()
        assert code == ExitCode.OK, err + nodes.log("exec")
        unsigned = main(["ground", "status", "--timeout", "10", *flags])
        _, refused = capsys.readouterr()
    assert out.startswith("[idle] goal - step 0/0 ") and out.count("\n") == 1, out
    assert "arm-worker:down" in out and err == ""
    assert unsigned == ExitCode.BAD_INPUT and refused.count("\n") == 1, refused
    assert refused.startswith("oos ground: error: UNAUTHENTICATED: unsigned"), refused


def test_status_without_an_executive_is_one_error_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(["ground", "status", "--timeout", "0.5", "--connect", endpoint(free_port())])
    assert code == ExitCode.ERROR
    out, err = capsys.readouterr()
    assert out == ""
    assert err == "oos ground: error: no status from the executive within 0.5 s\n"


def test_foxglove_port_taken_is_one_error_line_naming_the_port(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        code = main(
            ["ground", "watch", "--foxglove", "--foxglove-port", str(port), "--timeout", "1"]
        )
    assert code == ExitCode.BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(f"oos ground: error: --foxglove-port {port}: ") and err.count("\n") == 1
    assert "Traceback" not in err


def test_missing_seqs_lists_the_holes_between_lowest_and_highest() -> None:
    from oos.ground.watcher import missing_seqs

    assert missing_seqs(set()) == []
    assert missing_seqs({7}) == []
    assert missing_seqs({3, 5, 8}) == [4, 6, 7]
