"""Starting and stopping oos nodes as child processes (`oos demo`, the tests, the benchmarks).

Every child gets its own log file, its own process group, and is killed when the block ends,
however it ends.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path


def free_port() -> int:
    """A TCP port on loopback that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def endpoint(port: int) -> str:
    """The Zenoh TCP endpoint of `port` on loopback."""
    return f"tcp/127.0.0.1:{port}"


class Nodes:
    """The children started in one `running_nodes()` block."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.children: dict[str, subprocess.Popen[bytes]] = {}

    def start(
        self,
        name: str,
        args: Sequence[str],
        env: dict[str, str] | None = None,
        prefix: Sequence[str] = (),
    ) -> subprocess.Popen[bytes]:
        """Starts `python -m oos ARGS` as `name`, logging to <logs>/<name>.log; `prefix` goes
        before it (`ip netns exec NS`: a command that execs the rest in the same process)."""
        self.logs.mkdir(parents=True, exist_ok=True)
        log = open(self.logs / f"{name}.log", "ab")  # noqa: SIM115 (closed with the child)
        full_env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        child = subprocess.Popen(
            [*prefix, sys.executable, "-m", "oos", *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=full_env,
            start_new_session=True,
        )
        log.close()
        self.children[name] = child
        return child

    def stop(self, name: str, sig: int = signal.SIGTERM, timeout: float = 5.0) -> int | None:
        """Stops one child (SIGTERM, then SIGKILL) and returns its exit status."""
        child = self.children.pop(name, None)
        if child is None:
            return None
        if child.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(child.pid, sig)
            try:
                child.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(child.pid, signal.SIGKILL)
                child.wait(timeout)
        return child.returncode

    def stop_all(self) -> None:
        for name in list(self.children):
            self.stop(name)

    def log(self, name: str) -> str:
        p = self.logs / f"{name}.log"
        return p.read_text(errors="replace") if p.exists() else ""


@contextmanager
def running_nodes(logs: Path) -> Iterator[Nodes]:
    """Yields a `Nodes`; every child still running at the end is stopped."""
    nodes = Nodes(logs)
    try:
        yield nodes
    finally:
        nodes.stop_all()


def wait_for(predicate: Callable[[], object], timeout: float, interval: float = 0.05) -> bool:
    """Polls `predicate()` until true or `timeout` seconds pass."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())
