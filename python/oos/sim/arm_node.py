"""`oos sim`: the simulated worker arm on Zenoh (msgs/README.md, msgs README "The arm").

    oos sim --scenario S --speed 0 --connect tcp/127.0.0.1:7447

Serves `<ns>/arm/worker/cmd` (one step per `ArmCommand`, `Ack` at once, then `ArmFeedback`
on `<ns>/arm/worker/feedback`) and `<ns>/arm/worker/state` (the ground truth), and holds
the liveliness token `<ns>/alive/arm-worker` while its session is open.

Every request is verified before the desk reads it (`arm_guard`): `--keys DIR` names the
onboard keys the executive signs with, and a request that does not verify is refused with
UNAUTHENTICATED, REPLAYED or FORBIDDEN and never acts. The anti-replay windows live in
`--sa-state FILE` (default: next to `--state-file`, else in the first `--keys` directory),
so a restarted arm never accepts a signature twice. `--insecure` (lab only) accepts
unsigned requests; with neither flag the node refuses to start.

An injected link drop is a real one: the whole session (queryables, publisher, token) is
closed and reopened T s later, so the executive sees exactly what a lost radio or cable
looks like (token deleted, queries unanswered), while the command in flight finishes on the
ground truth and its feedback is lost. Shape of the node: `main(conf, ...)` with argparse in
`sim_main` (the `oos sim` command), sessions in `with` blocks, one thread per queryable
iterating its channel.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType

import zenoh

from oos import msgs
from oos.cli.exit_codes import ExitCode
from oos.msgs import keys
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args
from oos.sim.arm_guard import RequestGuard, add_guard_arguments, guard_from_args
from oos.sim.desk import After, CommandDesk, Decision, read
from oos.sim.faults import FaultPlan, add_fault_arguments, faults_from_args
from oos.sim.outbox import FeedbackOutbox
from oos.sim.truth import GroundTruth

log = logging.getLogger("oos.sim.arm")

ARM = msgs.WORKER_ARM
ALIVE_NODE = msgs.ARM_NODE
"""Liveliness node name of the stub (`--alive-name` changes it)."""


class ArmNode:
    """One simulated arm: the ground truth, the command desk, and its (re)opened sessions."""

    def __init__(
        self,
        truth: GroundTruth,
        faults: FaultPlan,
        speed: float,
        ns: str,
        report: Path | None = None,
        alive_name: str = ALIVE_NODE,
        state_file: Path | None = None,
        guard: RequestGuard | None = None,
    ) -> None:
        self.truth = truth
        self.ns = ns
        self.guard = guard or RequestGuard(None, ns, insecure=True)
        self.report_path = report
        self.state_file = state_file
        self.alive_name = alive_name
        self.outbox = FeedbackOutbox(
            faults.feedback_delay, faults.duplicate_feedback, faults.reorder_feedback
        )
        self.desk = CommandDesk(truth, faults, speed, self.outbox.send, self.write_report)
        if state_file is not None and state_file.exists():
            self.recall(state_file)
        self.faults = faults
        self.stopping = threading.Event()
        self._wake = threading.Event()
        self._drop_for: float | None = None
        self._report_lock = threading.Lock()

    def stop(self) -> None:
        """Ask `run` to close the session and return (safe from a signal handler)."""
        self.stopping.set()
        self._wake.set()

    def run(self, conf: zenoh.Config) -> None:
        """Serve until `stop()`; reopen the session after every injected link drop."""
        while not self.stopping.is_set():
            self._serve_once(conf)
            drop, self._drop_for = self._drop_for, None
            if drop is not None and not self.stopping.is_set():
                log.warning("link dropped for %.2f s (injected)", drop)
                self.stopping.wait(drop)
                log.warning("link back")
        self.desk.wait_idle(timeout=5.0)
        self.outbox.close()
        self.write_report()

    def _serve_once(self, conf: zenoh.Config) -> None:
        with zenoh.open(conf) as session:
            cmd_q = session.declare_queryable(keys.arm_cmd(ARM, self.ns))
            state_q = session.declare_queryable(keys.arm_state(ARM, self.ns))
            stop_q = session.declare_queryable(keys.arm_stop(ARM, self.ns))
            pub = session.declare_publisher(
                keys.arm_feedback(ARM, self.ns), congestion_control=zenoh.CongestionControl.BLOCK
            )
            token = session.liveliness().declare_token(keys.alive(self.alive_name, self.ns))
            threads = [
                threading.Thread(target=self._serve_commands, args=(cmd_q,), daemon=True),
                threading.Thread(target=self._serve_state, args=(state_q,), daemon=True),
                threading.Thread(target=self._serve_stops, args=(stop_q,), daemon=True),
            ]
            for t in threads:
                t.start()
            self.outbox.attach(pub)
            log.info("arm node up on %s", self.ns)
            while not self.stopping.is_set() and self._drop_for is None:
                self._wake.wait(0.2)
                self._wake.clear()
            self.outbox.attach(None)
            token.undeclare()  # type: ignore[no-untyped-call]
        for t in threads:
            t.join(timeout=2.0)

    def _serve_commands(self, q: zenoh.Queryable[zenoh.Handler[zenoh.Query]]) -> None:
        _serve(q, self._command)

    def _command(self, query: zenoh.Query) -> None:
        data = _payload(query)
        refusal = self.guard.refusal(data)
        if refusal is not None:
            with query:
                query.reply(query.key_expr, msgs.encode(refusal))
            return
        decision = self.desk.decide(data)
        if decision.delay > 0:  # an injected late reply: the others are not held up
            threading.Thread(target=self._reply_late, args=(query, decision), daemon=True).start()
            return
        with query:
            query.reply(query.key_expr, msgs.encode(decision.ack))
        self._after(decision)

    def _reply_late(self, query: zenoh.Query, decision: Decision) -> None:
        with query:
            time.sleep(decision.delay)
            query.reply(query.key_expr, msgs.encode(decision.ack))

    def _serve_stops(self, q: zenoh.Queryable[zenoh.Handler[zenoh.Query]]) -> None:
        def stop(query: zenoh.Query) -> None:
            data = _payload(query)
            ack = self.guard.refusal(data) or self.desk.stop(data)
            with query:
                query.reply(query.key_expr, msgs.encode(ack))

        _serve(q, stop)

    def _after(self, decision: Decision) -> None:
        if decision.after is After.CRASH:
            log.error("crashing after accepting #%d (injected)", decision.number)
            time.sleep(0.1)  # let the Ack leave
            os._exit(ExitCode.INJECTED_CRASH)
        if decision.after is After.DROP_LINK:
            self.outbox.attach(None)  # before the step starts: none of its feedback gets out
            self._drop_for = self.faults.link_drops[decision.number]
            self._wake.set()
        if decision.command is not None:
            self.desk.start(decision)

    def _serve_state(self, q: zenoh.Queryable[zenoh.Handler[zenoh.Query]]) -> None:
        def state(query: zenoh.Query) -> None:
            with query:
                ok, data = self.state_reply(_payload(query))
                if ok:
                    query.reply(query.key_expr, data)
                else:
                    query.reply_err(data)

        _serve(q, state)

    def state_reply(self, data: bytes) -> tuple[bool, bytes]:
        """(True, StateReply) for a verified StateRequest (or an empty payload to an
        insecure arm), else (False, Ack)."""
        refusal = self.guard.refusal(data)
        if refusal is not None:
            return False, msgs.encode(refusal)
        rid = None
        if data.strip():
            req = read(data, msgs.StateRequest)
            if isinstance(req, msgs.Ack):
                return False, msgs.encode(req)
            rid = req.id
        arm, world = self.truth.snapshot()
        busy, now = self.desk.busy, max(0.0, self.desk.clock())
        reply = msgs.StateReply(id=rid, time=now, busy=busy, arm=arm, world=world)
        return True, msgs.encode(reply)

    def write_report(self) -> None:
        """Rewrite the `--report` and `--state-file` files (after every command that ended,
        an injected late BUSY, and at exit), each atomically."""
        with self._report_lock:
            desk = self.desk.memory()
            if self.report_path is not None:
                report = self.truth.report()
                report |= {"commands": desk["commands"], "late_busy": desk["late_busy"]}
                _write_atomically(self.report_path, json.dumps(report, indent=1) + "\n")
            if self.state_file is not None:
                saved = {"schema": STATE_SCHEMA, "truth": self.truth.memory(), "desk": desk}
                _write_atomically(self.state_file, json.dumps(saved) + "\n")

    def recall(self, path: Path) -> None:
        """Start from the state an earlier run of the node saved in `path` (a restart after a
        crash: the world and the ended commands are what they were). Raises ValueError
        naming the file when it cannot be used."""
        try:
            saved = json.loads(path.read_text(encoding="utf-8"))
            if saved.get("schema") != STATE_SCHEMA:
                raise ValueError(f"schema: expected {STATE_SCHEMA}, got {saved.get('schema')!r}")
            self.truth.recall(saved["truth"])
            self.desk.recall(saved["desk"])
        except (ValueError, KeyError, TypeError, AttributeError, msgs.DecodeError) as e:
            raise ValueError(f"{path}: cannot resume from this state file: {e}") from e
        log.warning("resumed from %s: %d commands accepted so far", path, self.desk.accepted)


def _payload(query: zenoh.Query) -> bytes:
    return query.payload.to_bytes() if query.payload is not None else b""


def _serve(
    q: zenoh.Queryable[zenoh.Handler[zenoh.Query]], handle: Callable[[zenoh.Query], None]
) -> None:
    """Hand every query of `q` to `handle`; a bug in it is logged and answered with an error
    Ack, and the queryable keeps serving (a stub that dies on one query would look like a
    link loss)."""
    for query in q:
        try:
            handle(query)
        except Exception as e:
            log.exception("a query on %s failed", query.key_expr)
            ack = msgs.Ack(
                id=None, code=msgs.ReplyCode.EXECUTION_ERROR, message=f"arm stub error: {e!r}"
            )
            with contextlib.suppress(Exception), query:
                query.reply_err(msgs.encode(ack))


STATE_SCHEMA = "oos.sim.state/1"
"""Schema of the `--state-file` the node saves and resumes from."""


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def main(
    conf: zenoh.Config,
    ns: str,
    scenario_path: str | Path,
    speed: float,
    faults: FaultPlan,
    report: Path | None = None,
    alive_name: str = ALIVE_NODE,
    state_file: Path | None = None,
    guard: RequestGuard | None = None,
) -> ExitCode:
    """Run the arm stub until SIGINT/SIGTERM; returns `ExitCode.OK`. Without a `guard`
    the arm accepts unsigned requests (insecure)."""
    truth = GroundTruth.from_scenario(scenario_path, faults)
    node = ArmNode(truth, faults, speed, ns, report, alive_name, state_file, guard)

    def on_signal(signum: int, frame: FrameType | None) -> None:
        node.stop()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
    node.run(conf)
    return ExitCode.OK


def build_parser() -> argparse.ArgumentParser:
    """The flags of `oos sim`."""
    p = argparse.ArgumentParser(prog="oos sim", description="simulated worker arm (ground truth)")
    p.add_argument("--scenario", required=True, help="scenario YAML: the true start state")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="divide simulated step durations by X (0 = instant)",
    )
    p.add_argument(
        "--report",
        type=Path,
        default=None,
        metavar="FILE",
        help="write a JSON summary here (after every step and at exit)",
    )
    p.add_argument(
        "--state-file",
        type=Path,
        default=None,
        metavar="FILE",
        help="save the true world and the ended commands here; resume from it on start",
    )
    p.add_argument("--alive-name", default=ALIVE_NODE, help="liveliness node name")
    add_guard_arguments(p)
    p.add_argument("-v", "--verbose", action="store_true", help="log every command")
    add_fault_arguments(p)
    add_session_arguments(p, "arm")
    return p


def sim_main(argv: Sequence[str] | None = None) -> ExitCode:
    """`oos sim`: parses `argv` and runs the node until SIGINT/SIGTERM (`ExitCode.OK`).

    Bad input raises: a `FaultError`, scenario error or any other ValueError, or an OSError,
    all reported by `oos.cli.main` as `oos sim: error: ...` with `ExitCode.BAD_INPUT`. An
    injected crash ends the process with `ExitCode.INJECTED_CRASH`."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="oos sim: %(message)s",
        stream=sys.stderr,
    )
    if args.speed < 0:
        raise ValueError(f"--speed: expected a factor >= 0, got {args.speed:g}")
    faults = faults_from_args(args)
    conf = config_from_args(args)
    ns = namespace_from_args(args)
    guard = guard_from_args(args, ns)
    try:
        return main(
            conf, ns, args.scenario, args.speed, faults, args.report, args.alive_name,
            args.state_file, guard,
        )  # fmt: skip
    finally:
        guard.close()
