"""The executive and arm stub of a benchmark run, started the same way by every benchmark.

    exec_port, sim_port = start_exec_and_sim(nodes, creds, SCENARIO, work / "exec.sqlite")

The executive listens on a free port with its state in `state_db`; the arm stub connects
to it, listens on a port of its own (for a session that watches the arm directly) and runs
at speed 0. Both take their keys (and, with `tls`, their certificates) from `creds`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from oos.deploy.processes import Nodes, endpoint, free_port
from oos.security.provision import Credentials

__all__ = ["start_exec_and_sim"]


def start_exec_and_sim(
    nodes: Nodes,
    creds: Credentials,
    scenario: Path,
    state_db: Path,
    tls: bool = False,
    sim_flags: Sequence[str] = (),
) -> tuple[int, int]:
    """Starts `oos exec` and `oos sim` (with `sim_flags`); their ports (exec, sim)."""
    exec_port, sim_port = free_port(), free_port()
    exec_args = ["exec", "--scenario", str(scenario), "--listen", endpoint(exec_port)]
    exec_args += ["--state-db", str(state_db), *creds.node_flags("exec", tls)]
    nodes.start("exec", exec_args)
    sim_args = ["sim", "--scenario", str(scenario), "--connect", endpoint(exec_port)]
    sim_args += ["--listen", endpoint(sim_port), "--speed", "0", *creds.node_flags("sim", tls)]
    nodes.start("sim", [*sim_args, *sim_flags])
    return exec_port, sim_port
