"""`oos demo`: the main job, end to end (README.md, "What `make demo` shows").

Starts the arm stub, the link simulator and the executive as separate processes on loopback,
submits the module exchange of the paper's Fig. 4 (an inner module of a plate is replaced by a
spare; a neighbour must be moved away and back) from an in-process ground station, with one
injected operator failure (a face the gripper cannot hold) and one ground blackout during
execution. Shows live progress, prints a summary and writes before/after pictures.

Every run makes its own keys in OUT/keys (`security.provision.make_credentials`): the
ground station signs the goal with the operator key, the executive accepts only that
(and the observer key), and `oos replay --verify` re-checks the recorded MACs with them.
The nodes talk mutual TLS with the run's certificates (through the link simulator, which
relays the encrypted bytes) unless `--no-tls`.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import msgspec
import yaml
import zenoh
from rich.console import Console

from oos import msgs
from oos.cli.exit_codes import CommandError, ExitCode
from oos.data import SCENARIOS
from oos.deploy.processes import endpoint, free_port, running_nodes, wait_for
from oos.ground.station import send
from oos.ground.watcher import QUIET_EVENTS, GroundWatcher, follow
from oos.msgs import keys
from oos.msgs.session import TLS_NAMES, TlsOptions, session_config
from oos.security import Signer
from oos.security.provision import Credentials, make_credentials
from oos.sim.link_cli import link_args

DEFAULT_SCENARIO = SCENARIOS / "exchange-plate-3x3.yaml"
LEASE_MS = 1000


def add_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("demo", help="run the main job end to end")
    p.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO)
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="logs, pictures, state")
    p.add_argument("--speed", type=float, default=4.0, help="arm stub speed-up")
    p.add_argument("--blackout-start", type=float, default=4.0, help="seconds after the goal")
    p.add_argument("--blackout", type=float, default=5.0, help="blackout length, seconds")
    p.add_argument("--no-fault", action="store_true", help="skip the injected failure")
    p.add_argument("--timeout", type=float, default=180.0)
    p.add_argument(
        "--no-tls",
        action="store_true",
        help="plain TCP between the nodes (commands are still signed); default: mutual TLS",
    )
    p.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="FILE.mcap",
        help="record the executive onboard here (default: OUT/session.mcap); the demo then "
        "re-runs it offline with oos replay --verify",
    )
    p.set_defaults(run=run)


def _plan_preview(
    scenario: Path, console: Console
) -> tuple[msgs.Goal, list[dict[str, object]], str]:
    """Plans in-process once (building the workspace model if needed) to pick the fault."""
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.domain.planner import plan_scenario
    from oos.executive.scenario.goals import placement_message
    from oos.executive.scenario.loader import load_scenario

    sc = load_scenario(scenario)
    with console.status("workspace model: loading (built on first use, a few seconds)"):
        kin = kinematics_for(sc)
    outcome = plan_scenario(sc, kin)  # advances sc.state; only its goals are used below
    if outcome.steps is None:
        raise CommandError(ExitCode.NO_PLAN, f"{scenario}: no plan exists: {outcome.failure}")
    placements = tuple(placement_message(g) for g in sc.goals)
    return msgs.Goal(id="exchange-1", sender="demo", placements=placements), outcome.steps, sc.name


def run(args: argparse.Namespace) -> int:
    console = Console()
    out: Path = args.out
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    args.record = args.record or out / "session.mcap"
    goal, preview, name = _plan_preview(args.scenario, console)
    picks = [s for s in preview if s["op"] == "pick"]
    fault = picks[1] if len(picks) > 1 and not args.no_fault else None
    console.print(f"[bold]oos demo[/bold]: scenario {name}, {len(preview)}-step plan")
    if fault:
        console.print(
            f"  injected failure: face {fault['face']} of {fault['module']} cannot be grasped"
        )
    console.print(
        f"  ground blackout: {args.blackout:.0f} s, {args.blackout_start:.0f} s after the goal"
    )

    exec_port, link_port = free_port(), free_port()
    schedule = out / "contact.yaml"
    creds = make_credentials(out / "keys")  # fresh keys and certificates for every run
    signer = Signer.from_key_file(creds.operator_key)
    tls = not args.no_tls
    console.print(
        f"  security: signed commands (keys in {out / 'keys'}), "
        + ("mutual TLS between the nodes" if tls else "plain TCP (--no-tls)")
    )
    with running_nodes(out / "logs") as nodes:
        common = ["--lease-ms", str(LEASE_MS)]
        nodes.start(
            "exec",
            [
                "exec",
                "--scenario",
                str(args.scenario),
                "--listen",
                endpoint(exec_port),
                "--state-db",
                str(out / "exec.sqlite"),
                "--record",
                str(args.record),
                *common,
                *creds.node_flags("exec", tls=tls),
            ],
        )
        sim = [
            "sim",
            "--scenario",
            str(args.scenario),
            "--connect",
            endpoint(exec_port),
            "--speed",
            str(args.speed),
            "--report",
            str(out / "arm-report.json"),
            *common,
            *creds.node_flags("sim", tls=tls),
        ]
        if fault:
            sim += ["--ungraspable", f"{fault['module']}:{fault['face']}"]
        nodes.start("sim", sim)
        conf = session_config(
            connect=[endpoint(link_port)],
            lease_ms=LEASE_MS,
            tls=TlsOptions(creds.tls, TLS_NAMES["ground"], "ground") if tls else None,
        )
        watcher = GroundWatcher()
        with zenoh.open(conf) as session:
            ns = keys.DEFAULT_NS
            sub = session.declare_subscriber(keys.all_tm(ns))  # subscribe first, then announce
            token = session.liveliness().declare_token(keys.alive(msgs.GROUND_NODE, ns))
            schedule.write_text(
                yaml.safe_dump(
                    {"blackouts": [{"start": args.blackout_start + 1.0, "duration": args.blackout}]}
                )
            )
            nodes.start("link", link_args(link_port, exec_port, schedule))
            # Peers do not route for each other: the ground sees the arm only through the
            # executive's status (links), which is what a ground station would look at anyway.
            up = _drain_until(
                sub,
                watcher,
                lambda: (
                    watcher.status is not None
                    and watcher.status.links.get(msgs.ARM_NODE) == msgs.LinkState.UP
                ),
                60,
            )
            if not up:
                raise CommandError(
                    ExitCode.ERROR, f"the executive did not report the arm; see {out / 'logs'}"
                )
            started = time.monotonic()
            ack = send(session, ns, goal, signer=signer)
            console.print(f"goal {goal.id}: {ack.code} {ack.message}")
            if ack.code != msgs.ReplyCode.OK:
                raise CommandError(ExitCode.NO_PLAN, f"goal {goal.id}: {ack.code} {ack.message}")
            follow(sub, watcher, console, args.timeout, quiet=QUIET_EVENTS)
            elapsed = time.monotonic() - started
            _drain_until(sub, watcher, lambda: not watcher.gaps(), 5)  # the last buffered ones
            token.undeclare()  # type: ignore[no-untyped-call]
    report = (
        json.loads((out / "arm-report.json").read_text())
        if (out / "arm-report.json").exists()
        else {}
    )
    return _summary(args, watcher, report, elapsed, console, out)


def _drain_until(
    sub: zenoh.Subscriber[zenoh.Handler[zenoh.Sample]],
    watcher: GroundWatcher,
    done: Callable[[], bool],
    timeout: float,
) -> bool:
    """Feeds `watcher` with what arrives until `done()` holds or `timeout` seconds pass."""

    def drained_and_done() -> bool:
        while (s := sub.try_recv()) is not None:
            watcher.take(str(s.key_expr), s.payload.to_bytes())
        return done()

    return wait_for(drained_and_done, timeout)


def _list(value: object) -> list[object]:
    return list(value) if isinstance(value, list) else []


def _verify(recording: Path, console: Console, keys_dir: Path) -> bool:
    """Re-runs the executive offline on its own recording: the same decisions (the
    authentication verdicts included, the MACs re-checked with `keys_dir`)?"""
    from oos.executive.recording.verify import core_for, verify

    report = verify(recording, core_for(recording), [keys_dir])
    d = report.divergence
    what = "same decisions" if d is None else f"DIVERGES at output {d.index}"
    console.print(
        f"  recording:         {recording} ({report.inputs} inputs, {report.outputs} outputs); "
        f"oos replay --verify: {what}"
    )
    return report.ok


def _summary(
    args: argparse.Namespace,
    watcher: GroundWatcher,
    report: dict[str, object],
    elapsed: float,
    console: Console,
    out: Path,
) -> int:
    from oos.executive.scenario.loader import load_scenario
    from oos.executive.world.snapshot import world_snapshot
    from oos.figures.client import draw_before_after

    st = watcher.status
    kinds = [e.kind for e in watcher.events]
    executed = [str(x) for x in _list(report.get("executed"))]
    violations = [str(x) for x in _list(report.get("violations"))]
    before = world_snapshot(load_scenario(args.scenario).state)
    after = watcher.worlds[-1].world if watcher.worlds else before
    truth = msgspec.convert(report["world"], msgs.WorldSnapshot) if "world" in report else None
    agree = truth is not None and msgspec.to_builtins(truth.modules) == msgspec.to_builtins(
        after.modules
    )
    picture = out / "client-before-after.png"
    draw_before_after(
        before,
        after,
        picture,
        f"{st.state if st else '?'}: {len(executed)} operators, {st.replans if st else 0} replans",
    )
    console.print()
    console.print("[bold]summary[/bold]")
    console.print(
        f"  result:            {st.state if st else 'no status'} ({st.detail if st else ''})"
    )
    console.print(
        f"  operators run:     {len(executed)} (plan length {st.step_total if st else 0})"
    )
    console.print(
        f"  replans:           {st.replans if st else 0} (failures: {kinds.count('step_failed')})"
    )
    console.print(
        f"  telemetry:         {len(watcher.seen)} messages, {len(watcher.gaps())} missing, "
        f"{watcher.repeats} repeats dropped"
    )
    ground = [
        e.message
        for e in watcher.events
        if e.kind in ("link_lost", "link_restored") and e.message.startswith("ground")
    ]
    console.print(
        f"  ground blackout:   {args.blackout:.0f} s planned; seen onboard: "
        f"{'; '.join(ground) or 'none'}"
    )
    console.print(
        f"  arm ground truth:  {'equals' if agree else 'DIFFERS FROM'} the executive's model; "
        f"invariant violations: {len(violations)}"
    )
    console.print(f"  time:              {elapsed:.1f} s at speed x{args.speed:g}")
    console.print(f"  picture:           {picture}")
    console.print(f"  logs:              {out / 'logs'}")
    verified = _verify(args.record, console, Credentials(args.out / "keys").ground_keys)
    ok = (
        verified
        and st is not None
        and st.state == msgs.ExecState.DONE
        and agree
        and not violations
        and not watcher.gaps()
    )
    if not ok:
        raise CommandError(ExitCode.ERROR, f"the run did not end as expected; see {out / 'logs'}")
    return ExitCode.OK
