"""Linux network namespaces for a deployment's hosts (`oos deploy netns`, as root).

One namespace per host, `oos-<deployment>-<host>`, its loopback up; one veth pair per two
hosts that talk (layout.py), created straight into the two namespaces (no interface ever
exists outside them) with its /30 addresses. No route leads out: the namespaces reach only
each other. Removing a namespace removes its veths; a process still inside one is killed
first (`ip netns pids`), so `remove` leaves nothing behind whatever state it finds.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
import uuid
from collections.abc import Sequence

from oos.deploy.layout import PREFIX, Layout


class NetnsError(OSError):
    """An `ip` command failed: the message quotes it and what it said."""


def ip(*args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Runs `ip ARGS`; raises NetnsError with its stderr when it fails and `check`."""
    try:
        res = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20)
    except FileNotFoundError:
        raise NetnsError("`ip` (iproute2) is not installed") from None
    if check and res.returncode != 0:
        raise NetnsError(f"ip {' '.join(args)}: {res.stderr.strip() or res.returncode}")
    return res


def permitted() -> tuple[bool, str]:
    """Can this process make network namespaces? (yes/no, and why not)."""
    name = f"{PREFIX}-probe-{uuid.uuid4().hex[:8]}"
    try:
        res = ip("netns", "add", name, check=False)
    except NetnsError as e:
        return False, str(e)
    if res.returncode != 0:
        return False, f"`ip netns add` is not permitted here: {res.stderr.strip()}"
    ip("netns", "del", name, check=False)
    return True, ""


def existing(prefix: str) -> list[str]:
    """The network namespaces whose name starts with `prefix`."""
    res = ip("-json", "netns", "list", check=False)
    if res.returncode != 0 or not res.stdout.strip():
        return []
    import json

    return sorted(e["name"] for e in json.loads(res.stdout) if e["name"].startswith(prefix))


def create(layout: Layout) -> list[str]:
    """Makes every namespace and veth of `layout`; returns the namespaces made."""
    made: list[str] = []
    try:
        for host in layout.dep.hosts:
            ns = layout.netns(host)
            assert ns is not None
            ip("netns", "add", ns)
            made.append(ns)
            ip("-n", ns, "link", "set", "lo", "up")
        for v in layout.veths:
            na, nb = layout.netns(v.a), layout.netns(v.b)
            assert na is not None and nb is not None
            ip("link", "add", v.ifname, "netns", na, "type", "veth", "peer", "name", v.ifname,
               "netns", nb)  # fmt: skip
            for host, ns in ((v.a, na), (v.b, nb)):
                ip("-n", ns, "addr", "add", f"{v.address(host)}/30", "dev", v.ifname)
                ip("-n", ns, "link", "set", v.ifname, "up")
    except BaseException:
        remove(made)
        raise
    return made


def pids_in(ns: str) -> list[int]:
    res = ip("netns", "pids", ns, check=False)
    return [int(x) for x in res.stdout.split()] if res.returncode == 0 else []


def kill_inside(namespaces: Sequence[str], grace: float = 5.0) -> None:
    """SIGTERM every process in the namespaces, then SIGKILL what is left after `grace` s."""
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 2.0)):
        pids = [p for ns in namespaces for p in pids_in(ns)]
        if not pids:
            return
        for p in pids:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(p, sig)
        end = time.monotonic() + wait
        while time.monotonic() < end and any(pids_in(ns) for ns in namespaces):
            time.sleep(0.05)


def remove(namespaces: Sequence[str]) -> None:
    """Kills what runs inside and deletes the namespaces (their veths go with them)."""
    kill_inside(namespaces)
    for ns in namespaces:
        ip("netns", "del", ns, check=False)


def exec_prefix(ns: str | None) -> list[str]:
    """The words that run a command inside namespace `ns` (none for this machine)."""
    return [] if ns is None else ["ip", "netns", "exec", ns]
