"""The fault mixes of the campaign: what one run injects, drawn from a seed.

A run takes two fault kinds in turn from `KINDS` (run i the kinds 2i and 2i+1, modulo
their number: any 9 runs in a row cover every kind), draws 0 or 1 more, and the parameters
of each (which command, how long, when). Command-numbered faults use the arm stub's own
flags (oos/sim/README.md); timed ones are carried out by the run (campaign.run) at an
offset from the moment the goal is sent; link faults are schedules of the two `oos link`
relays (ground <-> executive, arm <-> executive). The same seed always draws the same mix.
"""

from __future__ import annotations

import json
import random
from dataclasses import dataclass, field
from typing import Any

KINDS = (
    "operator_failure",
    "jammed_lock",
    "ungraspable_face",
    "arm_link_drop",
    "arm_link_fade",
    "arm_crash",
    "exec_kill",
    "ground_blackout",
    "feedback_delay",
    "feedback_duplicate",
    "feedback_reorder",
    "clock_skew",
    "cpu_starvation",
    "late_busy_abort",
    "oversized_tc",
    "malformed_tc",
    "tc_resend",
)
"""Every fault kind a run can draw."""

FAIL_CODES = ("EXECUTION_ERROR", "TIMEOUT", "INFEASIBLE")


@dataclass
class Fault:
    """One injected fault: its kind and parameters (JSON-ready, for the results file)."""

    kind: str
    params: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> str:
        inner = " ".join(f"{k}={_short(v)}" for k, v in self.params.items())
        return f"{self.kind}({inner})"


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.2f}"
    return json.dumps(v) if isinstance(v, list | dict) else str(v)


@dataclass
class Mix:
    """Everything one run injects."""

    index: int
    seed: str
    scenario: str
    faults: list[Fault]

    @property
    def kinds(self) -> list[str]:
        return [f.kind for f in self.faults]

    def of(self, kind: str) -> Fault | None:
        return next((f for f in self.faults if f.kind == kind), None)

    def sim_flags(self) -> list[str]:
        """The `oos sim` fault flags of this mix."""
        out: list[str] = []
        for f in self.faults:
            p = f.params
            if f.kind == "operator_failure":
                out += ["--fail", f"{p['command']}:{p['code']}"]
            elif f.kind == "jammed_lock":
                a, b = p["lock"]
                out += ["--jam-lock", f"{a[0]}:{a[1]},{b[0]}:{b[1]}"]
            elif f.kind == "ungraspable_face":
                out += ["--ungraspable", f"{p['face'][0]}:{p['face'][1]}"]
            elif f.kind == "arm_link_drop":
                out += ["--drop-link", f"{p['command']}:{p['seconds']:.2f}"]
            elif f.kind == "arm_crash" and p["how"] == "crash_at":
                out += ["--crash-at", str(p["command"])]
            elif f.kind == "feedback_delay":
                out += ["--feedback-delay", f"{p['seconds']:.2f}"]
            elif f.kind == "feedback_duplicate":
                out += ["--duplicate-feedback"]
            elif f.kind == "feedback_reorder":
                out += ["--reorder-feedback"]
            elif f.kind == "clock_skew":
                out += ["--clock-skew", f"{p['seconds']:.2f}"]
            elif f.kind == "late_busy_abort":
                out += ["--late-busy", f"{p['command']}:{p['seconds']:.2f}"]
        return out

    def link_schedule(self, kind: str, goal_at: float) -> dict[str, Any]:
        """The schedule of one relay (`ground_blackout` or `arm_link_fade`), in the relay's
        seconds, for a goal sent `goal_at` s after the relay started."""
        f = self.of(kind)
        if f is None:
            return {}
        p = f.params
        edge = {"start": round(goal_at + p["at"], 3), "duration": round(p["seconds"], 3)}
        return {"blackouts": [edge | {"down": p["down"], "up": p["up"]}]}


def draw(index: int, seed: int, scenarios: dict[str, list[dict[str, Any]]]) -> Mix:
    """The mix of run `index` of campaign `seed`; `scenarios` maps a scenario file to the
    plan steps the planner gives for it (faults name its commands, picks and locks)."""
    key = f"oos-faults:{seed}:{index}"
    rng = random.Random(key)
    scenario = rng.choice(sorted(scenarios))
    steps = scenarios[scenario]
    n = len(steps)
    turn = {KINDS[(2 * index) % len(KINDS)], KINDS[(2 * index + 1) % len(KINDS)]}
    kinds = sorted(turn) + rng.sample(sorted(set(KINDS) - turn), rng.randint(0, 1))
    faults = [Fault(k, _params(k, rng, steps, n)) for k in sorted(kinds, key=KINDS.index)]
    return Mix(index, key, scenario, faults)


def _when(rng: random.Random) -> float:
    """An offset from the goal (s): while the plan runs, at speed 0 about a second or two."""
    return rng.uniform(0.0, 1.5)


def _params(kind: str, rng: random.Random, steps: list[dict[str, Any]], n: int) -> dict[str, Any]:
    command = rng.randint(1, n)
    if kind == "operator_failure":
        return {"command": command, "code": rng.choice(FAIL_CODES)}
    if kind == "jammed_lock":
        locks = [s for s in steps if s["op"] == "unlock" and "worker" not in (s["a"][0], s["b"][0])]
        s = rng.choice(locks)
        return {"lock": [list(s["a"]), list(s["b"])]}
    if kind == "ungraspable_face":
        s = rng.choice([s for s in steps if s["op"] == "pick"])
        return {"face": [s["module"], s["face"]]}
    if kind == "arm_link_drop":
        return {"command": command, "seconds": rng.uniform(0.3, 2.0)}
    if kind in ("arm_link_fade", "ground_blackout"):
        down = "fade" if kind == "arm_link_fade" else rng.choice(("cut", "fade"))
        up = rng.choice(("resume", "reset"))
        return {"at": _when(rng), "seconds": rng.uniform(0.5, 2.5), "down": down, "up": up}
    if kind == "arm_crash":
        how = rng.choice(("crash_at", "kill"))
        restart = rng.uniform(0.2, 1.0)
        if how == "crash_at":
            return {"how": how, "command": command, "restart_after": restart}
        return {"how": how, "at": _when(rng), "restart_after": restart}
    if kind == "exec_kill":
        return {"at": rng.uniform(0.0, 2.0), "restart_after": rng.uniform(0.2, 1.0)}
    if kind == "feedback_delay":
        return {"seconds": rng.uniform(0.05, 0.4)}
    if kind == "clock_skew":
        return {"seconds": rng.choice((-1, 1)) * rng.uniform(1.0, 60.0)}
    if kind == "cpu_starvation":
        return {"at": _when(rng), "seconds": rng.uniform(1.0, 3.0), "processes": 2}
    if kind == "late_busy_abort":
        return {"command": command, "seconds": rng.uniform(0.5, 1.5)}
    if kind == "oversized_tc":
        return {"at": _when(rng), "placements": rng.choice((20_000, 50_000, 100_000))}
    if kind == "malformed_tc":
        chosen = rng.sample(MALFORMED, rng.randint(1, 3))
        return {"at": _when(rng), "payloads": sorted(chosen)}
    if kind == "tc_resend":
        return {"at": _when(rng)}
    return {}


MALFORMED = (
    "not_json",
    "truncated",
    "binary",
    "deep_nesting",
    "long_id",
    "unknown_kind",
    "wrong_schema",
    "bad_cell",
    "empty",
)
"""The malformed telecommands a run may send (`malformed` makes their bytes)."""


def malformed(name: str) -> bytes:
    """The bytes of one malformed telecommand (MALFORMED)."""
    placement = {"module": "M9", "cell": [-1, 0, 0]}
    goal = {"schema": "oos.tc/1", "kind": "goal", "id": "bad-1", "placements": [placement]}
    return {
        "not_json": b"this is not json",
        "truncated": b'{"schema": "oos.tc/1", "kind": "goal", "id": "bad-1", "placem',
        "binary": bytes(range(256)) * 4,
        "deep_nesting": b'{"schema": "oos.tc/1", "kind": "abort", "id": '
        + b"[" * 1000
        + b"]" * 1000
        + b"}",
        "long_id": json.dumps(goal | {"id": "x" * 129}).encode(),
        "unknown_kind": json.dumps(goal | {"kind": "selfdestruct"}).encode(),
        "wrong_schema": json.dumps(goal | {"schema": "oos.tc/99"}).encode(),
        "bad_cell": json.dumps(goal | {"placements": [placement | {"cell": [1, 2]}]}).encode(),
        "empty": b"",
    }[name]


def oversized(n: int, goal_id: str) -> bytes:
    """A goal of `n` placements (each valid on its own), about 46 bytes each."""
    placements = [{"module": f"X{i}", "cell": [i, 0, 0]} for i in range(n)]
    doc = {"schema": "oos.tc/1", "kind": "goal", "id": goal_id, "placements": placements}
    return json.dumps(doc).encode()
