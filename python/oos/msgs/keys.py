"""Every Zenoh key expression of the wire contract, as functions of the namespace.

msgs/README.md: a servicer's keys live under `oos/<servicer id>`. Nodes, recorders and
tests build keys only through these functions, so the layout can change in one place.

    >>> tc()
    'oos/servicer1/tc'
    >>> arm_cmd("worker", "oos/servicer2")
    'oos/servicer2/arm/worker/cmd'
"""

from __future__ import annotations

__all__ = [
    "DEFAULT_NS",
    "alive",
    "alive_node",
    "all_alive",
    "all_arms",
    "all_keys",
    "all_tm",
    "arm_cmd",
    "arm_feedback",
    "arm_state",
    "arm_stop",
    "exec_log",
    "exec_status",
    "namespace",
    "tc",
    "tm_event",
    "tm_plan",
    "tm_status",
    "tm_world",
]

DEFAULT_NS = "oos/servicer1"
"""The namespace used when none is given: one servicer called `servicer1`."""

_FORBIDDEN = frozenset("/*$?#")


def _chunk(name: str, what: str) -> str:
    """Check that `name` is one non-empty key chunk, so it cannot add levels or wildcards."""
    if not name or any(c in _FORBIDDEN for c in name) or name != name.strip():
        raise ValueError(f"{what} must be a non-empty key chunk without / * $ ? #, got {name!r}")
    return name


def _ns(ns: str) -> str:
    """Check a namespace: non-empty chunks separated by '/', no wildcards."""
    if not ns or any(not c or any(x in _FORBIDDEN for x in c) for c in ns.split("/")):
        raise ValueError(f"namespace must be chunks like 'oos/servicer1', got {ns!r}")
    return ns


def namespace(servicer_id: str) -> str:
    """The namespace of a servicer: `oos/<servicer_id>`."""
    return f"oos/{_chunk(servicer_id, 'servicer id')}"


def tc(ns: str = DEFAULT_NS) -> str:
    """Queryable: telecommands ground -> executive; the reply is an `Ack`."""
    return f"{_ns(ns)}/tc"


def tm_status(ns: str = DEFAULT_NS) -> str:
    """Publication: executive `Status`."""
    return f"{_ns(ns)}/tm/status"


def tm_plan(ns: str = DEFAULT_NS) -> str:
    """Publication: the current `Plan`, sent again after every replan."""
    return f"{_ns(ns)}/tm/plan"


def tm_event(ns: str = DEFAULT_NS) -> str:
    """Publication: `Event`s (things that happened once)."""
    return f"{_ns(ns)}/tm/event"


def tm_world(ns: str = DEFAULT_NS) -> str:
    """Publication: the executive's world model, `WorldTelemetry`."""
    return f"{_ns(ns)}/tm/world"


def arm_cmd(arm: str, ns: str = DEFAULT_NS) -> str:
    """Queryable on the arm: one `ArmCommand`; the reply is an `Ack`."""
    return f"{_ns(ns)}/arm/{_chunk(arm, 'arm')}/cmd"


def arm_feedback(arm: str, ns: str = DEFAULT_NS) -> str:
    """Publication by the arm: `ArmFeedback` for the command it runs."""
    return f"{_ns(ns)}/arm/{_chunk(arm, 'arm')}/feedback"


def arm_state(arm: str, ns: str = DEFAULT_NS) -> str:
    """Queryable on the arm: a `StateRequest` gets a `StateReply` (the ground truth)."""
    return f"{_ns(ns)}/arm/{_chunk(arm, 'arm')}/state"


def arm_stop(arm: str, ns: str = DEFAULT_NS) -> str:
    """Queryable on the arm: an `ArmStop` halts the running command safely; reply `Ack`."""
    return f"{_ns(ns)}/arm/{_chunk(arm, 'arm')}/stop"


def alive(node: str, ns: str = DEFAULT_NS) -> str:
    """Liveliness token of one node (`executive`, `ground`, an arm name); loss = link down."""
    return f"{_ns(ns)}/alive/{_chunk(node, 'node')}"


def exec_log(ns: str = DEFAULT_NS) -> str:
    """Queryable of the executive's onboard recording (`oos ground fetch-log`)."""
    return f"{_ns(ns)}/exec/log"


def exec_status(ns: str = DEFAULT_NS) -> str:
    """Queryable of the executive's current `Status` (`oos ground status`, a one-shot question
    that needs no `ground` liveliness token and no telemetry subscription)."""
    return f"{_ns(ns)}/exec/status"


def all_keys(ns: str = DEFAULT_NS) -> str:
    """Wildcard for everything of one servicer (what a recorder subscribes to)."""
    return f"{_ns(ns)}/**"


def all_tm(ns: str = DEFAULT_NS) -> str:
    """Wildcard for all telemetry of one servicer (what a ground station subscribes to)."""
    return f"{_ns(ns)}/tm/*"


def all_arms(ns: str = DEFAULT_NS) -> str:
    """Wildcard for every key of every arm of one servicer."""
    return f"{_ns(ns)}/arm/**"


def all_alive(ns: str = DEFAULT_NS) -> str:
    """Wildcard for the liveliness tokens of every node of one servicer."""
    return f"{_ns(ns)}/alive/*"


def alive_node(key: str, ns: str = DEFAULT_NS) -> str | None:
    """The node name of a liveliness key of `ns` (inverse of `alive`), else None.

    A liveliness subscriber on `all_alive(ns)` uses it to tell which link came or went.
    """
    prefix = f"{_ns(ns)}/alive/"
    if not key.startswith(prefix):
        return None
    node = key.removeprefix(prefix)
    return node if node and not any(c in _FORBIDDEN for c in node) else None
