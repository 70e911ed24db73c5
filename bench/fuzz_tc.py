"""Fuzz run over Zenoh: malformed and mutated telecommands against a running executive.

Starts `oos exec` and `oos sim` with the credentials of `oos.security.provision` (the flags
of `Credentials.node_flags`, `--tls` with `--tls`), sends N cases of bench/tc_cases.py to
`<ns>/tc` one after the other, seeded, and checks that:

- every case is answered with a reply code (no query times out);
- every answer is one the case may get (a changed byte never gets past the MAC, an
  observer's command is FORBIDDEN, a replay REPLAYED, ...): "surprises" otherwise;
- the executive and the arm are still running and their logs hold no traceback;
- afterwards a valid signed goal is accepted and reaches `done` with the arm stub.

A case that happened to be a valid goal (a goal without its optional `sender`) is accepted
and runs; the content mutations start from a goal that leaves every module where it is, so
such a goal moves nothing or little. The run waits for it to end (and aborts it with a
signed abort after GOAL_TIMEOUT) before the next case.

Prints the counts per reply code and per mutation kind. The cases follow the seed, but the
keys are new each run: a byte flip that lands in a MAC may then make another character, so
a few cases can move between UNAUTHENTICATED and FORMAT_ERROR from run to run. Not a CI
test (10,000 cases take a minute or two); tests/executive/node/test_exec_tc_fuzz.py runs
the same with 100.

Run: .venv/bin/python bench/fuzz_tc.py [--cases 10000] [--seed 1] [--tls] [--json]
     (or `make fuzz`)
"""

from __future__ import annotations

import argparse
import copy
import functools
import json
import signal
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType

import zenoh
from bench_nodes import start_exec_and_sim
from tc_cases import NS, Case, CaseMaker, FuzzKeys

from oos import msgs
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, running_nodes, wait_for
from oos.executive.scenario.goals import Goal, placement_message
from oos.executive.scenario.loader import load_scenario
from oos.msgs import keys
from oos.msgs.names import GROUND_NODE
from oos.msgs.session import TlsOptions, session_config
from oos.security import as_object, load_key_file
from oos.security.provision import Credentials, make_credentials

SCENARIO = SCENARIOS / "stack-10-move-3.yaml"
QUERY_TIMEOUT = 30.0
"""Seconds to wait for an answer: a goal is planned before it is answered, and the planner
may take its 10 s limit on a goal that has no plan."""
NO_REPLY = "NO_REPLY"
DONE_TIMEOUT = 120.0
GOAL_TIMEOUT = 60.0
"""How long a case that was a valid goal after all may run before it is aborted."""
SLOW = 1.0
"""An answer slower than this (seconds) is listed in the report (not a failure)."""


@dataclass
class Report:
    """What one fuzz run found (see the module docstring)."""

    cases: int = 0
    codes: Counter[str] = field(default_factory=Counter)
    kinds: dict[str, Counter[str]] = field(default_factory=dict)
    surprises: list[str] = field(default_factory=list)
    goals_run: int = 0  # cases that were valid goals after all, run to their end
    cleanups: int = 0  # of those, aborted because they did not end in GOAL_TIMEOUT
    alive: dict[str, bool] = field(default_factory=dict)
    tracebacks: dict[str, int] = field(default_factory=dict)
    final: str = ""
    seconds: float = 0.0
    stopped: str = ""  # why the run ended early (a node had ended)
    slow: list[str] = field(default_factory=list)
    exits: dict[str, int | None] = field(default_factory=dict)

    @property
    def unanswered(self) -> int:
        return self.codes[NO_REPLY]

    @property
    def clean(self) -> bool:
        return (
            self.unanswered == 0
            and not self.surprises
            and all(self.alive.values())
            and not any(self.tracebacks.values())
            and self.final == "done"
            and not self.stopped
        )

    def take(self, case: Case, code: str, message: str) -> None:
        self.cases += 1
        self.codes[code] += 1
        self.kinds.setdefault(case.kind, Counter())[code] += 1
        if code not in case.allowed:
            head = case.payload[:160].decode("ascii", "replace")
            self.surprises.append(
                f"#{case.n} {case.kind}: {code} {message[:200]} (payload of "
                f"{len(case.payload)} bytes: {head})"
            )

    def table(self) -> str:
        codes = sorted(self.codes, key=lambda c: -self.codes[c])
        width = max(len(k) for k in self.kinds) if self.kinds else 4
        lines = [f"{self.cases} telecommands in {self.seconds:.0f} s; per reply code:"]
        lines += [f"  {c:<18} {self.codes[c]:>6}" for c in codes]
        lines.append("per mutation kind:")
        head = "".join(f"{c[:12]:>13}" for c in codes)
        lines.append(f"  {'kind':<{width}} {'cases':>6}{head}")
        for kind in sorted(self.kinds):
            row = self.kinds[kind]
            cells = "".join(f"{row[c] or '':>13}" for c in codes)
            lines.append(f"  {kind:<{width}} {sum(row.values()):>6}{cells}")
        lines.append(
            f"unanswered {self.unanswered}, surprises {len(self.surprises)}, valid goals after "
            f"all {self.goals_run} (aborted {self.cleanups}), alive {self.alive}, "
            f"tracebacks {self.tracebacks}, valid goal afterwards: {self.final}"
        )
        if self.slow:
            lines.append(f"answers slower than {SLOW} s: {len(self.slow)}: {self.slow[:10]}")
        if self.stopped:
            lines.append(f"STOPPED EARLY: {self.stopped} (exit statuses {self.exits})")
        lines += [f"  surprise {s}" for s in self.surprises[:20]]
        return "\n".join(lines)

    def as_json(self) -> dict[str, object]:
        return {
            "cases": self.cases,
            "codes": dict(self.codes),
            "kinds": {k: dict(v) for k, v in self.kinds.items()},
            "surprises": self.surprises,
            "goals_run": self.goals_run,
            "cleanups": self.cleanups,
            "alive": self.alive,
            "tracebacks": self.tracebacks,
            "final": self.final,
            "seconds": round(self.seconds, 1),
            "stopped": self.stopped,
            "slow": self.slow,
            "exits": self.exits,
            "clean": self.clean,
        }


def ask(session: zenoh.Session, payload: bytes) -> tuple[str, str]:
    """(reply code, message) of the executive's answer to one telecommand payload."""
    replies = session.get(keys.tc(NS), payload=payload, timeout=QUERY_TIMEOUT)
    for reply in replies:
        sample = reply.ok if reply.ok is not None else reply.err
        if sample is None:
            continue
        data = sample.payload.to_bytes()
        try:
            ack = msgs.decode(data, msgs.Ack)
        except msgs.DecodeError as e:
            if reply.err is not None and data.lower().startswith(b"timeout"):
                break  # zenoh's own error reply when the query timed out
            return "UNREADABLE_REPLY", str(e)
        return str(ack.code), ack.message
    return NO_REPLY, f"no reply within {QUERY_TIMEOUT} s"


def _session_config(creds: Credentials, port: int, tls: bool) -> zenoh.Config:
    """A ground station's session to the executive on `port` (its certificate with TLS)."""
    options = TlsOptions(creds.tls, GROUND_NODE, "ground") if tls else None
    return session_config(connect=[endpoint(port)], tls=options)


class StatusWatch:
    """The latest `Status` of the executive, from `tm/status` (a ground token held).

    A callback keeps the latest status only: a subscriber queue nobody drains while the
    cases run would fill, stall this session's receiving and with it the executive's
    replies to it."""

    def __init__(self, session: zenoh.Session) -> None:
        self.status: msgs.Status | None = None
        self.sub = session.declare_subscriber(keys.tm_status(NS), self._take)
        self.token = session.liveliness().declare_token(keys.alive(GROUND_NODE, NS))

    def _take(self, sample: zenoh.Sample) -> None:
        self.status = msgs.decode(sample.payload.to_bytes(), msgs.Status)

    def latest(self) -> msgs.Status | None:
        return self.status

    def until(self, predicate: Callable[[msgs.Status], bool], timeout: float) -> bool:
        return wait_for(lambda: (s := self.latest()) is not None and predicate(s), timeout)


def run(
    count: int,
    seed: int,
    work: Path,
    tls: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Report:
    """One fuzz run of `count` cases in `work` (keys, state, logs); the report."""
    creds = make_credentials(work / "keys")
    fuzz_keys = FuzzKeys(
        load_key_file(creds.operator_key),
        load_key_file(creds.observer_key),
        load_key_file(creds.onboard_key),
    )
    scenario = load_scenario(SCENARIO)
    placements = [as_object(placement_message(g)) for g in scenario.goals]
    at = scenario.state
    in_place = [
        as_object(placement_message(Goal(g.module, at.cell_of[g.module], at.rot_of[g.module])))
        for g in scenario.goals
    ]
    maker = CaseMaker(seed, fuzz_keys, placements, in_place)
    report = Report()
    with running_nodes(work / "logs") as nodes:
        port, _ = start_exec_and_sim(nodes, creds, SCENARIO, work / "exec.sqlite", tls)
        with zenoh.open(_session_config(creds, port, tls)) as session:
            watch = StatusWatch(session)
            arm_up = lambda s: s.links.get("arm-worker") == msgs.LinkState.UP  # noqa: E731
            if not watch.until(arm_up, 60):
                raise RuntimeError(f"the executive never saw the arm: {nodes.log('exec')[-2000:]}")
            t0 = time.monotonic()
            for case in maker.cases(count):
                dead = [name for name, child in nodes.children.items() if child.poll() is not None]
                if dead:  # every further case would only time out
                    report.stopped = f"{', '.join(dead)} ended before case #{case.n}"
                    break
                asked = time.monotonic()
                code, message = ask(session, case.payload)
                report.take(case, code, message)
                if (took := time.monotonic() - asked) > SLOW:
                    head = case.payload[:400].decode("ascii", "replace")
                    report.slow.append(f"#{case.n} {case.kind} {code}: {took:.1f} s: {head}")
                    if progress is not None:
                        progress(f"slow answer: {report.slow[-1]}")
                if code == "OK" and case.goal:  # a valid goal after all: let it end
                    report.goals_run += 1
                    if not watch.until(functools.partial(_ended, f"fz-{case.n}"), GOAL_TIMEOUT):
                        ask(session, maker.abort(case.n))
                        report.cleanups += 1
                if progress is not None and report.cases % 1000 == 0:
                    slow = f", {len(report.slow)} slow" if report.slow else ""
                    progress(f"{report.cases} cases, {time.monotonic() - t0:.0f} s{slow}")
            report.seconds = time.monotonic() - t0
            if not report.stopped:
                report.final = final_goal(session, watch, maker, count)
        report.alive = {name: child.poll() is None for name, child in nodes.children.items()}
        report.exits = {name: child.returncode for name, child in nodes.children.items()}
        report.tracebacks = {name: nodes.log(name).count("Traceback") for name in nodes.children}
    return report


def _ended(goal_id: str, status: msgs.Status) -> bool:
    """True once the goal `goal_id` is no longer running (done, aborted, held safe)."""
    ended = {msgs.ExecState.DONE, msgs.ExecState.ABORTED, msgs.ExecState.HOLDING_SAFE}
    return status.goal_id == goal_id and status.state in ended


def final_goal(session: zenoh.Session, watch: StatusWatch, maker: CaseMaker, n: int) -> str:
    """Sends a signed abort (whatever the cases left) and then the scenario's goal, signed;
    returns the state it ends in ("done" when it was reached)."""
    ask(session, maker.abort(n))
    settled = {msgs.ExecState.IDLE, msgs.ExecState.ABORTED, msgs.ExecState.DONE}
    watch.until(lambda s: s.state in settled, 30)
    goal = {
        "schema": "oos.tc/2",
        "kind": "goal",
        "id": "fz-final",
        "sender": "fuzz",
        "placements": copy.deepcopy(maker.placements),
    }
    code, message = ask(session, maker.signed(goal))
    if code != "OK":
        return f"refused {code}: {message}"
    done = watch.until(
        lambda s: s.goal_id == "fz-final" and s.state == msgs.ExecState.DONE, DONE_TIMEOUT
    )
    status = watch.latest()
    return "done" if done else f"not done: {status.state if status else 'no status'}"


def _interrupted(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tls", action="store_true", help="all nodes and this client over mTLS")
    ap.add_argument("--keep", type=Path, default=None, help="keep keys, state and logs here")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupted)  # so that the nodes are stopped too
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        report = run(args.cases, args.seed, work, args.tls, lambda s: print(s, flush=True))
    print(report.table())
    if args.json:
        print(json.dumps(report.as_json()))
    return 0 if report.clean else 1


if __name__ == "__main__":
    sys.exit(main())
