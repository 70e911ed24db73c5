"""Roles: which actions a security association may command.

Each SA has one role. An action is read from the (authenticated) command itself: a
telecommand's `kind`, a ground query's `kind` (`status`, `fetch-log`), or the `schema` of
an arm-link message. A command whose action no role grants is FORBIDDEN like one beyond
its SA's role.

| role       | actions                                              | held by                  |
|------------|------------------------------------------------------|--------------------------|
| `operator` | goal, pause, resume, abort, status, fetch-log        | a ground operator        |
| `observer` | status, fetch-log                                    | a ground observer        |
| `onboard`  | arm-command, arm-stop, arm-state                     | the executive (arm link) |

An operator may also observe: a ground station needs one key, not two.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum, unique
from typing import Any

__all__ = ["ROLE_ACTIONS", "Role", "action_of", "permits"]


@unique
class Role(StrEnum):
    """What an SA may do. Values are the words in key files."""

    OPERATOR = "operator"
    OBSERVER = "observer"
    ONBOARD = "onboard"


_OBSERVE = frozenset({"status", "fetch-log"})

ROLE_ACTIONS: Mapping[Role, frozenset[str]] = {
    Role.OPERATOR: frozenset({"goal", "pause", "resume", "abort"}) | _OBSERVE,
    Role.OBSERVER: _OBSERVE,
    Role.ONBOARD: frozenset({"arm-command", "arm-stop", "arm-state"}),
}
"""The actions each role grants."""

_ARM_SCHEMAS = {
    "oos.arm.cmd": "arm-command",
    "oos.arm.stop": "arm-stop",
    "oos.arm.state_request": "arm-state",
}


def action_of(command: Mapping[str, Any]) -> str | None:
    """The action a command asks for, or None when it names none this table knows."""
    schema = command.get("schema")
    if isinstance(schema, str):
        family = schema.partition("/")[0]
        if family in _ARM_SCHEMAS:
            return _ARM_SCHEMAS[family]
    kind = command.get("kind")
    return kind if isinstance(kind, str) else None


def permits(role: Role, action: str | None) -> bool:
    """True when `role` grants `action`."""
    return action is not None and action in ROLE_ACTIONS[role]
