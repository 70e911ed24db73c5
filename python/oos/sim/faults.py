"""Fault injection for the arm stub: what to break, from flags and from a YAML script.

The executive's recovery paths (docs/domain.md#replanning) are only believable if they are driven by
faults it cannot see coming, so the stub reads a script of them up front. Command numbers are
1-based counts of *accepted* commands (the ones the stub replied OK to), so a script keeps its
meaning whatever the executive sends in between that gets refused. The YAML format is in
`oos/sim/README.md`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oos.msgs import FACES, GRIPPER_FACE, WORKER_ARM, ReplyCode
from oos.sim.oracle.scenario import read_yaml

Port = tuple[str, str]
LockKey = frozenset[Port]

FAIL_CODES = (ReplyCode.EXECUTION_ERROR, ReplyCode.TIMEOUT, ReplyCode.INFEASIBLE)
"""The codes a failed feedback may carry (msgs README, `feedback`)."""

_KEYS = {
    "fail",
    "jammed_locks",
    "ungraspable_faces",
    "link_drops",
    "crash_at",
    "feedback_delay",
    "duplicate_feedback",
    "reorder_feedback",
    "clock_skew",
    "late_busy",
}


class FaultError(ValueError):
    """A fault script or flag that cannot be used; the message names the entry."""


@dataclass
class FaultPlan:
    """Every fault to inject. Empty = a healthy arm."""

    fail: dict[int, ReplyCode] = field(default_factory=dict)
    """Accepted command number -> code its terminal feedback fails with (no fault named)."""
    jammed_locks: set[LockKey] = field(default_factory=set)
    """Lock pairs whose unlock always fails with EXECUTION_ERROR and a JammedLock fault."""
    ungraspable_faces: set[Port] = field(default_factory=set)
    """Module faces whose pick always fails with EXECUTION_ERROR and an UngraspableFace."""
    link_drops: dict[int, float] = field(default_factory=dict)
    """Accepted command number -> seconds the Zenoh session stays closed after its Ack."""
    crash_at: int | None = None
    """Accepted command number after whose Ack the process exits with status 17."""
    feedback_delay: float = 0.0
    """Seconds every feedback message is held back before it is published."""
    duplicate_feedback: bool = False
    """Publish every feedback message twice."""
    reorder_feedback: bool = False
    """Swap every two consecutive feedback messages (a lone one goes out after REORDER_HOLD)."""
    clock_skew: float = 0.0
    """Seconds the arm's clock is ahead of the true time (negative: behind): deadlines are
    judged and feedback stamped on that clock."""
    late_busy: dict[int, float] = field(default_factory=dict)
    """Accepted command number N -> seconds: the command that would be accepted as #N is
    answered BUSY that many seconds late instead, once, and does not run (nor count)."""


def lock_key(a: Port, b: Port) -> LockKey:
    """The unordered pair of ports of a lock, as faults and steps are compared."""
    return frozenset((a, b))


def _port(v: Any, where: str) -> Port:
    if (
        not isinstance(v, list | tuple)
        or len(v) != 2
        or not all(isinstance(x, str) and x for x in v)
    ):
        raise FaultError(f"{where}: expected [module, face], got {v!r}")
    if v[1] not in FACES and tuple(v) != (WORKER_ARM, GRIPPER_FACE):
        raise FaultError(f"{where}: unknown face {v[1]!r} (one of {' '.join(FACES)})")
    return (v[0], v[1])


def _count(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 1:
        raise FaultError(f"{where}: expected a command number >= 1, got {v!r}")
    return v


def _seconds(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not v >= 0:
        raise FaultError(f"{where}: expected seconds >= 0, got {v!r}")
    return float(v)


def _skew(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or v != v or abs(v) > 1e6:
        raise FaultError(f"{where}: expected seconds (may be negative), got {v!r}")
    return float(v)


def _code(v: Any, where: str) -> ReplyCode:
    try:
        code = ReplyCode(v)
    except ValueError:
        code = None
    if code not in FAIL_CODES:
        raise FaultError(f"{where}: expected one of {', '.join(FAIL_CODES)}, got {v!r}")
    return code


def parse_faults(doc: Any, where: str = "faults") -> FaultPlan:
    """A `FaultPlan` from an already-parsed YAML document (None = no faults)."""
    plan = FaultPlan()
    if doc is None:
        return plan
    if not isinstance(doc, dict):
        raise FaultError(f"{where}: expected a mapping, got {type(doc).__name__}")
    for k in sorted(map(str, doc)):
        if k not in _KEYS:
            raise FaultError(f"{where}: unknown key {k!r} (allowed: {', '.join(sorted(_KEYS))})")
    for i, e in enumerate(doc.get("fail") or []):
        w = f"{where}: fail[{i}]"
        if not isinstance(e, dict) or "command" not in e:
            raise FaultError(f"{w}: expected {{command: N, code: CODE}}, got {e!r}")
        plan.fail[_count(e["command"], w)] = _code(e.get("code", "EXECUTION_ERROR"), w)
    for i, e in enumerate(doc.get("jammed_locks") or []):
        w = f"{where}: jammed_locks[{i}]"
        if not isinstance(e, list) or len(e) != 2:
            raise FaultError(f"{w}: expected [[module, face], [module, face]], got {e!r}")
        plan.jammed_locks.add(lock_key(_port(e[0], w), _port(e[1], w)))
    for i, e in enumerate(doc.get("ungraspable_faces") or []):
        plan.ungraspable_faces.add(_port(e, f"{where}: ungraspable_faces[{i}]"))
    for i, e in enumerate(doc.get("link_drops") or []):
        w = f"{where}: link_drops[{i}]"
        if not isinstance(e, dict) or "command" not in e or "seconds" not in e:
            raise FaultError(f"{w}: expected {{command: N, seconds: T}}, got {e!r}")
        plan.link_drops[_count(e["command"], w)] = _seconds(e["seconds"], w)
    if doc.get("crash_at") is not None:
        plan.crash_at = _count(doc["crash_at"], f"{where}: crash_at")
    plan.feedback_delay = _seconds(doc.get("feedback_delay", 0.0), f"{where}: feedback_delay")
    for i, e in enumerate(doc.get("late_busy") or []):
        w = f"{where}: late_busy[{i}]"
        if not isinstance(e, dict) or "command" not in e or "seconds" not in e:
            raise FaultError(f"{w}: expected {{command: N, seconds: T}}, got {e!r}")
        plan.late_busy[_count(e["command"], w)] = _seconds(e["seconds"], w)
    plan.duplicate_feedback = _flag(doc, "duplicate_feedback", where)
    plan.reorder_feedback = _flag(doc, "reorder_feedback", where)
    plan.clock_skew = _skew(doc.get("clock_skew", 0.0), f"{where}: clock_skew")
    return plan


def _flag(doc: dict[Any, Any], key: str, where: str) -> bool:
    value = doc.get(key, False)
    if not isinstance(value, bool):
        raise FaultError(f"{where}: {key}: expected true or false, got {value!r}")
    return value


def load_faults(path: str | Path) -> FaultPlan:
    """Read a fault script (YAML, see oos/sim/README.md)."""
    return parse_faults(read_yaml(path, FaultError), str(path))


def add_fault_arguments(parser: argparse.ArgumentParser) -> None:
    """The fault flags of `oos sim`; they add to what `--faults FILE` says."""
    g = parser.add_argument_group("fault injection (added to --faults)")
    g.add_argument("--faults", metavar="FILE.yaml", help="fault script (see oos/sim/README.md)")
    g.add_argument(
        "--fail",
        action="append",
        default=[],
        metavar="N[:CODE]",
        help="fail accepted command N (default code EXECUTION_ERROR)",
    )
    g.add_argument(
        "--jam-lock",
        action="append",
        default=[],
        metavar="M:F,M:F",
        help="jam the lock between two faces, e.g. M9:-x,M8:+x",
    )
    g.add_argument(
        "--ungraspable",
        action="append",
        default=[],
        metavar="M:F",
        help="a module face the gripper cannot hold, e.g. M9:+y",
    )
    g.add_argument(
        "--drop-link",
        action="append",
        default=[],
        metavar="N:T",
        help="close the Zenoh session for T s after accepting command N",
    )
    g.add_argument(
        "--crash-at",
        type=int,
        default=None,
        metavar="N",
        help="exit with status 17 after accepting command N",
    )
    g.add_argument(
        "--feedback-delay",
        type=float,
        default=None,
        metavar="D",
        help="hold every feedback back D seconds",
    )
    g.add_argument("--duplicate-feedback", action="store_true", help="publish every feedback twice")
    g.add_argument(
        "--reorder-feedback",
        action="store_true",
        help="swap every two consecutive feedback messages",
    )
    g.add_argument(
        "--clock-skew",
        type=float,
        default=None,
        metavar="S",
        help="the arm's clock runs S seconds ahead (negative: behind)",
    )
    g.add_argument(
        "--late-busy",
        action="append",
        default=[],
        metavar="N:T",
        help="answer the command that would be accepted as #N with BUSY, T s late",
    )


def _flag_port(text: str, flag: str) -> Port:
    module, sep, face = text.strip().rpartition(":")
    if not sep:
        raise FaultError(f"{flag}: expected MODULE:FACE, got {text!r}")
    return _port([module, face], flag)


def faults_from_args(args: argparse.Namespace) -> FaultPlan:
    """The fault plan of `--faults FILE` with the single-fault flags added on top."""
    plan = load_faults(args.faults) if args.faults else FaultPlan()
    for text in args.fail:
        n, _, code = text.partition(":")
        plan.fail[_count(_int(n, "--fail"), "--fail")] = _code(code or "EXECUTION_ERROR", "--fail")
    for text in args.jam_lock:
        a, sep, b = text.partition(",")
        if not sep:
            raise FaultError(f"--jam-lock: expected M:F,M:F, got {text!r}")
        plan.jammed_locks.add(lock_key(_flag_port(a, "--jam-lock"), _flag_port(b, "--jam-lock")))
    for text in args.ungraspable:
        plan.ungraspable_faces.add(_flag_port(text, "--ungraspable"))
    for text in args.drop_link:
        n, sep, t = text.partition(":")
        if not sep:
            raise FaultError(f"--drop-link: expected N:SECONDS, got {text!r}")
        plan.link_drops[_count(_int(n, "--drop-link"), "--drop-link")] = _seconds(
            _float(t, "--drop-link"), "--drop-link"
        )
    if args.crash_at is not None:
        plan.crash_at = _count(args.crash_at, "--crash-at")
    if args.feedback_delay is not None:
        plan.feedback_delay = _seconds(args.feedback_delay, "--feedback-delay")
    for text in args.late_busy:
        n, sep, t = text.partition(":")
        if not sep:
            raise FaultError(f"--late-busy: expected N:SECONDS, got {text!r}")
        plan.late_busy[_count(_int(n, "--late-busy"), "--late-busy")] = _seconds(
            _float(t, "--late-busy"), "--late-busy"
        )
    plan.duplicate_feedback |= bool(args.duplicate_feedback)
    plan.reorder_feedback |= bool(args.reorder_feedback)
    if args.clock_skew is not None:
        plan.clock_skew = _skew(args.clock_skew, "--clock-skew")
    return plan


def _int(text: str, flag: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise FaultError(f"{flag}: expected a command number, got {text!r}") from None


def _float(text: str, flag: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise FaultError(f"{flag}: expected seconds, got {text!r}") from None
