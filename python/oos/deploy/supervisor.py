"""Running a deployment: start every node, keep them, and remove everything afterwards.

`Running` is what `oos deploy up` and `oos deploy netns` do, and what the tests, the fleet
demo and bench/fleet.py use: it makes the namespaces (netns), writes the link schedules,
starts the nodes in order (routers, onboard nodes, links, ground) as children with a log
each in `<out>/logs/`, and writes `<out>/state.json` (mode, namespaces, the supervisor's and
every node's pid) whenever that changes. `close()` stops every node and removes the
namespaces. Each node carries `OOS_DEPLOYMENT=<name>` in its environment.

`down()` (`oos deploy down`) removes what a run left, whatever happened to it: it asks the
supervisor to stop, kills the recorded pids and every process marked with the
deployment's name, and deletes the namespaces of the file's hosts (and any the state file
names). It is safe to run twice, and when nothing runs.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from oos.deploy import netns
from oos.deploy.deployment import Deployment, Node
from oos.deploy.layout import (
    PREFIX,
    Layout,
    command,
    namespace_name,
    place,
    start_order,
    write_files,
)
from oos.deploy.processes import Nodes

MARK = "OOS_DEPLOYMENT"
"""The environment variable that marks a deployment's processes with its name."""


def default_out(dep: Deployment) -> Path:
    return Path("out") / "deploy" / dep.name


class Running:
    """One deployment started by this process (see the module doc)."""

    def __init__(self, dep: Deployment, mode: str, out: Path | None = None) -> None:
        self.dep = dep
        self.out = (out or default_out(dep)).resolve()
        self.layout: Layout = place(dep, mode, self.out)
        self.nodes = Nodes(self.out / "logs")
        self.namespaces: list[str] = []
        self.exits: dict[str, int] = {}

    @property
    def mode(self) -> str:
        return self.layout.mode

    def start(self, hold: Sequence[str] = ()) -> None:
        """Makes the hosts and starts every node but those of a kind in `hold`."""
        down(self.dep, self.out)  # a leftover of a run that crashed
        for d in (self.out / "logs", *(self.out / h for h in self.dep.hosts)):
            shutil.rmtree(d, ignore_errors=True)  # a new run: no state file to resume from
            d.mkdir(parents=True)
        write_files(self.layout)
        if self.mode == "netns":
            self.namespaces = netns.create(self.layout)
        self._save()
        for n in start_order(self.dep):
            if n.kind not in hold:
                self.start_node(n.name)

    def argv(self, name: str) -> list[str]:
        return command(self.layout, self.dep.node(name))

    def start_node(self, name: str) -> None:
        node = self.dep.node(name)
        prefix = netns.exec_prefix(self.layout.netns(node.host))
        self.nodes.start(name, self.argv(name), {MARK: self.dep.name}, prefix)
        self.exits.pop(name, None)
        self._save()

    def stop_node(self, name: str, sig: int = signal.SIGTERM) -> int | None:
        code = self.nodes.stop(name, sig)
        self._save()
        return code

    def alive(self, name: str) -> bool:
        child = self.nodes.children.get(name)
        return child is not None and child.poll() is None

    def oos(
        self, host: str, args: Sequence[str], timeout: float = 60.0
    ) -> subprocess.CompletedProcess[str]:
        """Runs one `oos ARGS` on `host` (in its namespace) and waits for it; its output is
        captured. A ground command gets the session flags of a client of the host's router
        from `ground_flags`."""
        prefix = netns.exec_prefix(self.layout.netns(host))
        env = {**os.environ, "PYTHONUNBUFFERED": "1", MARK: self.dep.name}
        return subprocess.run(
            [*prefix, sys.executable, "-m", "oos", *args],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
            stdin=subprocess.DEVNULL,
        )

    def popen(self, host: str, args: Sequence[str], **kw: object) -> subprocess.Popen[str]:
        """Starts one `oos ARGS` on `host` (in its namespace), not waited for."""
        prefix = netns.exec_prefix(self.layout.netns(host))
        env = {**os.environ, "PYTHONUNBUFFERED": "1", MARK: self.dep.name}
        return subprocess.Popen(  # type: ignore[call-overload, no-any-return]
            [*prefix, sys.executable, "-m", "oos", *args], text=True, env=env, **kw
        )

    def client_flags(self, host: str) -> list[str]:
        """`--mode client --connect ...` for a one-shot node on `host` (its router)."""
        return client_flags(self.layout, host)

    def poll(self) -> list[tuple[str, int]]:
        """Nodes that ended since the last call: (name, exit code)."""
        ended = []
        for name, child in self.nodes.children.items():
            code = child.poll()
            if code is not None and name not in self.exits:
                self.exits[name] = code
                ended.append((name, code))
        return ended

    def close(self) -> None:
        """Stops every node (the ground first, the routers last: a fleet recorder still
        reaches the executives), removes the namespaces and the state file."""
        for n in reversed(start_order(self.dep)):
            self.nodes.stop(n.name)
        self.nodes.stop_all()
        if self.namespaces:
            netns.remove(self.namespaces)
            self.namespaces = []
        with contextlib.suppress(FileNotFoundError):
            (self.out / "state.json").unlink()

    def _save(self) -> None:
        state = {
            "deployment": self.dep.name,
            "file": str(self.dep.path),
            "mode": self.mode,
            "supervisor": os.getpid(),
            "namespaces": self.namespaces,
            "nodes": {n: c.pid for n, c in self.nodes.children.items()},
        }
        tmp = self.out / "state.json.new"
        tmp.write_text(json.dumps(state, indent=1))
        tmp.replace(self.out / "state.json")

    def __enter__(self) -> Running:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def client_flags(layout: Layout, host: str) -> list[str]:
    """The flags of a one-shot ground command on `host`: a client of its router (the first
    one listed), signing with the deployment's ground credentials."""
    routers = [n for n in layout.dep.of_kind("router") if n.host == host]
    if not routers:
        raise ValueError(f"{layout.dep.path}: host {host} has no router to connect to")
    r = routers[0]
    return [
        "--mode",
        "client",
        "--connect",
        f"tcp/127.0.0.1:{r.port}",
        "--lease-ms",
        str(layout.dep.lease_ms),
        *layout.credentials.node_flags("ground"),
    ]


def ground_host(dep: Deployment) -> str:
    """The host of the first ground station or recorder (else of the first router)."""
    for kind in ("ground", "recorder", "router"):
        nodes: list[Node] = dep.of_kind(kind)
        if nodes:
            return nodes[0].host
    return dep.hosts[0]


def read_state(out: Path) -> dict[str, object] | None:
    try:
        state = json.loads((out / "state.json").read_text())
    except (OSError, ValueError):
        return None
    return state if isinstance(state, dict) else None


def _marked(name: str) -> list[int]:
    """Pids of this machine's processes marked `OOS_DEPLOYMENT=<name>` (not this one)."""
    mark = f"{MARK}={name}".encode()
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) == os.getpid():
            continue
        try:
            env = (d / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if mark in env:
            out.append(int(d.name))
    return out


def process_gone(pid: int) -> bool:
    """No such process, or only its zombie is left (it has exited)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    with contextlib.suppress(OSError):
        if Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z":
            return True
    return False


def _kill(pids: Sequence[int], grace: float) -> None:
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 2.0)):
        live = [p for p in pids if not process_gone(p)]
        if not live:
            return
        for p in live:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(p, sig)
        end = time.monotonic() + wait
        while time.monotonic() < end and not all(process_gone(p) for p in live):
            time.sleep(0.05)


def down(dep: Deployment, out: Path | None = None, quiet: bool = False) -> list[str]:
    """Removes every process and namespace a run of `dep` left; returns what it removed."""
    out = (out or default_out(dep)).resolve()
    removed: list[str] = []
    state = read_state(out)
    if state is not None:
        sup = state.get("supervisor")
        if isinstance(sup, int) and sup != os.getpid() and not process_gone(sup) and _is_oos(sup):
            _kill([sup], 15.0)  # it stops its nodes and removes its namespaces itself
            removed.append(f"supervisor pid {sup}")
        nodes = state.get("nodes")
        pids = [p for p in nodes.values() if isinstance(p, int)] if isinstance(nodes, dict) else []
        mark = f"{MARK}={dep.name}".encode()
        live = [p for p in pids if not process_gone(p) and mark in _environ(p)]
        if live:
            _kill(live, 5.0)
            removed += [f"pid {p}" for p in live]
    marked = _marked(dep.name)
    if marked:
        _kill(marked, 5.0)
        removed += [f"pid {p}" for p in marked]
    names = {namespace_name(dep.name, h) for h in dep.hosts}
    listed = state.get("namespaces") if state is not None else None
    if isinstance(listed, list):
        names |= {str(n) for n in listed}
    with contextlib.suppress(netns.NetnsError):
        present = [n for n in netns.existing(f"{PREFIX}-") if n in names]
        if present:
            netns.remove(present)
            removed += [f"namespace {n}" for n in present]
    with contextlib.suppress(FileNotFoundError):
        (out / "state.json").unlink()
    if removed and not quiet:
        print(f"oos deploy down: removed {', '.join(removed)}")
    return removed


def _environ(pid: int) -> list[bytes]:
    try:
        return Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:
        return []


def _is_oos(pid: int) -> bool:
    try:
        return b"oos" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False
