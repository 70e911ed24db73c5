"""`oos sim`: the simulated worker arm on Zenoh (msgs/README.md, msgs README "The arm").

    oos sim --scenario S --speed 0 --connect tcp/127.0.0.1:7447

Serves `<ns>/arm/worker/cmd` (one step per `ArmCommand`, `Ack` at once, then `ArmFeedback`
on `<ns>/arm/worker/feedback`) and `<ns>/arm/worker/state` (the ground truth), and holds
the liveliness token `<ns>/alive/arm-worker` while its session is open.

An injected link drop is a real one: the whole session (queryables, publisher, token) is
closed and reopened T s later, so the executive sees exactly what a lost radio or cable
looks like (token deleted, queries unanswered), while the command in flight finishes on the
ground truth and its feedback is lost. Shape of the node: `main(conf, ...)` with argparse in
`sim_main` (the `oos sim` command), sessions in `with` blocks, one thread per queryable
iterating its channel.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from types import FrameType

import zenoh

from oos import msgs
from oos.cli.exit_codes import ExitCode
from oos.msgs import keys
from oos.msgs.session import add_session_arguments, config_from_args, namespace_from_args
from oos.sim.desk import After, CommandDesk, Decision
from oos.sim.faults import FaultPlan, add_fault_arguments, faults_from_args
from oos.sim.outbox import FeedbackOutbox
from oos.sim.truth import GroundTruth

log = logging.getLogger("oos.sim.arm")

ARM = "worker"
ALIVE_NODE = "arm-worker"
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
    ) -> None:
        self.truth = truth
        self.ns = ns
        self.report_path = report
        self.alive_name = alive_name
        self.outbox = FeedbackOutbox(faults.feedback_delay, faults.duplicate_feedback)
        self.desk = CommandDesk(truth, faults, speed, self.outbox.send, self.write_report)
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
            pub = session.declare_publisher(
                keys.arm_feedback(ARM, self.ns), congestion_control=zenoh.CongestionControl.BLOCK
            )
            token = session.liveliness().declare_token(keys.alive(self.alive_name, self.ns))
            threads = [
                threading.Thread(target=self._serve_commands, args=(cmd_q,), daemon=True),
                threading.Thread(target=self._serve_state, args=(state_q,), daemon=True),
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
        for query in q:
            with query:
                data = query.payload.to_bytes() if query.payload is not None else b""
                decision = self.desk.decide(data)
                query.reply(query.key_expr, msgs.encode(decision.ack))
            self._after(decision)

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
        for query in q:
            with query:
                ok, data = self.state_reply(query.payload.to_bytes() if query.payload else b"")
                if ok:
                    query.reply(query.key_expr, data)
                else:
                    query.reply_err(data)

    def state_reply(self, data: bytes) -> tuple[bool, bytes]:
        """(True, StateReply) for an empty payload or a StateRequest, else (False, Ack)."""
        rid = None
        if data.strip():
            try:
                rid = msgs.decode(data, msgs.StateRequest).id
            except msgs.DecodeError as e:
                return False, msgs.encode(msgs.Ack(id=e.id, code=e.code, message=str(e)))
        arm, world = self.truth.snapshot()
        reply = msgs.StateReply(id=rid, time=time.time(), busy=self.desk.busy, arm=arm, world=world)
        return True, msgs.encode(reply)

    def write_report(self) -> None:
        """Rewrite the `--report` file (after every executed step and at exit), atomically."""
        if self.report_path is None:
            return
        with self._report_lock:
            tmp = self.report_path.with_suffix(self.report_path.suffix + ".tmp")
            tmp.write_text(json.dumps(self.truth.report(), indent=1) + "\n", encoding="utf-8")
            tmp.replace(self.report_path)


def main(
    conf: zenoh.Config,
    ns: str,
    scenario_path: str | Path,
    speed: float,
    faults: FaultPlan,
    report: Path | None = None,
    alive_name: str = ALIVE_NODE,
) -> ExitCode:
    """Run the arm stub until SIGINT/SIGTERM; returns `ExitCode.OK`."""
    truth = GroundTruth.from_scenario(scenario_path, faults)
    node = ArmNode(truth, faults, speed, ns, report, alive_name)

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
    p.add_argument("--alive-name", default=ALIVE_NODE, help="liveliness node name")
    p.add_argument("-v", "--verbose", action="store_true", help="log every command")
    add_fault_arguments(p)
    add_session_arguments(p)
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
    return main(conf, ns, args.scenario, args.speed, faults, args.report, args.alive_name)
