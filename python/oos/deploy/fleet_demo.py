"""`oos deploy demo` (`make demo-fleet`): two servicers exchange a module at the same time.

The packaged fleet (data/deployments/fleet.yaml) runs in network namespaces when this
process may make them (root), else as local processes, and says which. Everything the
ground does happens on the ground host, as a ground operator would do it there: `oos ground
submit` of the exchange (the scenario's own goal) to each servicer at once, `oos ground
watch --all` showing both side by side until both goals end, `oos ground fetch-log` of each
executive's onboard recording. The space links start when both executives are up, so their
one blackout (the same window on both links) falls during execution. Afterwards: each
servicer's telemetry from the fleet recording (seq gaps), its arm's ground truth against
the executive's model, and `oos replay --verify` of each onboard recording.
"""

from __future__ import annotations

import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from importlib.resources import files
from pathlib import Path

import msgspec
from rich.console import Console

from oos import msgs
from oos.cli.exit_codes import CommandError, ExitCode
from oos.deploy import netns
from oos.deploy.deployment import Deployment, load_deployment
from oos.deploy.supervisor import Running, ground_host
from oos.ground.watcher import GroundWatcher

FLEET = Path(str(files("oos.data") / "deployments" / "fleet.yaml"))
"""The packaged deployment of the demo."""


def wait_executives(running: Running, timeout: float) -> None:
    """Until every executive of the deployment reports its arm up, asked on its own host
    (a client of its onboard router: no space link needed). CommandError on timeout."""
    end = time.monotonic() + timeout
    for ex in running.dep.of_kind("executive"):
        assert ex.servicer is not None
        flags = running.client_flags(ex.host)
        while True:
            r = running.oos(ex.host, ["ground", "status", "--servicer", ex.servicer, "--timeout",
                                      "2", *flags], timeout=30)  # fmt: skip
            if r.returncode == 0 and f"{msgs.ARM_NODE}:up" in r.stdout:
                break
            if time.monotonic() > end:
                raise CommandError(
                    ExitCode.ERROR,
                    f"{ex.name} did not report its arm within {timeout:g} s; "
                    f"see {running.out / 'logs'}",
                )
            time.sleep(0.5)


def wait_ground_sees(running: Running, timeout: float) -> None:
    """Until the ground host reaches every executive (a status query answered through the
    ground router and the space link). CommandError on timeout."""
    host = ground_host(running.dep)
    flags = running.client_flags(host)
    end = time.monotonic() + timeout
    for s in running.dep.servicers:
        while running.oos(host, ["ground", "status", "--servicer", s, "--timeout", "2", *flags],
                          timeout=30).returncode != 0:  # fmt: skip
            if time.monotonic() > end:
                raise CommandError(
                    ExitCode.ERROR, f"the ground does not reach {s} within {timeout:g} s"
                )
            time.sleep(0.3)


def fleet_telemetry(recording: Path) -> dict[str, GroundWatcher]:
    """Each servicer's telemetry in a fleet recording, as a ground station takes it."""
    from oos.executive.recording.mcap_log import read_all
    from oos.ground.fleet import FleetView

    view = FleetView()
    records, _ = read_all(recording)
    for r in records:
        if "/tm/" in r.topic:
            view.take(r.topic, r.data)
    return view.watchers


def _mode(local: bool, console: Console) -> str:
    if local:
        console.print("hosts: local processes (--local)")
        return "local"
    ok, why = netns.permitted()
    if not ok:
        console.print(f"[yellow]hosts: {why}: running every host as local processes instead")
        return "local"
    console.print("hosts: one Linux network namespace each, joined by veth pairs (10.77.k.0/30)")
    return "netns"


def run_fleet_demo(file: Path | None, out: Path, local: bool, timeout: float) -> int:
    console = Console()
    dep = load_deployment(file or FLEET)
    servicers = dep.servicers
    console.print(f"[bold]oos fleet demo[/bold]: deployment {dep.name}, servicers "
                  f"{', '.join(servicers)}, each exchanging a module")  # fmt: skip
    mode = _mode(local, console)
    ground = ground_host(dep)
    with Running(dep, mode, out / "deploy") as running:
        running.start(hold=("link",))
        with console.status("waiting for the executives (workspace model built on first use)"):
            wait_executives(running, 180)
        for ln in dep.of_kind("link"):
            running.start_node(ln.name)
        console.print(f"space links up: {_blackouts(dep)}")
        flags = running.client_flags(ground)
        watch = running.popen(ground, ["ground", "watch", "--all", "--until", "done",
                                       "--timeout", str(timeout), *flags])  # fmt: skip
        wait_ground_sees(running, 30)  # then the goals at once, before the blackout
        with ThreadPoolExecutor(len(servicers)) as pool:
            acks = list(pool.map(lambda s: _submit(running, ground, s, flags), servicers))
        for s, (code, text) in zip(servicers, acks, strict=True):
            console.print(f"goal exchange-{s}: {text.strip()}")
            if code != 0:
                watch.kill()
                raise CommandError(ExitCode.ERROR, f"{s} refused the goal: {text.strip()}")
        try:
            watched = watch.wait(timeout + 30)
        except subprocess.TimeoutExpired:
            watch.kill()
            watched = -1
        for s in servicers:  # what a ground station gets of each onboard recording
            to = str((out / f"{s}-fetched.mcap").resolve())
            r = running.oos(ground, ["ground", "fetch-log", "--servicer", s, "--out", to, *flags])
            console.print(f"fetch-log {s}: {(r.stdout or r.stderr).strip()}")
        reports = {ex.servicer: running.layout.dir(ex) / f"{ex.name}-report.json"
                   for ex in dep.of_kind("arm")}  # fmt: skip
        recorder = next((n for n in dep.of_kind("recorder")), None)
        recording = running.layout.dir(recorder) / str(recorder.file) if recorder else None
        if recorder is not None:
            running.stop_node(recorder.name)  # its file complete, with its summary
    return _summary(dep, console, watched, reports, recording, out)


def _submit(running: Running, host: str, servicer: str, flags: list[str]) -> tuple[int, str]:
    sc = next(n.scenario for n in running.dep.of_kind("executive") if n.servicer == servicer)
    r = running.oos(host, ["ground", "submit", str(sc), "--id", f"exchange-{servicer}",
                           "--servicer", servicer, *flags], timeout=60)  # fmt: skip
    return r.returncode, r.stdout + r.stderr


def _blackouts(dep: Deployment) -> str:
    parts = []
    for ln in dep.of_kind("link"):
        s = ln.schedule
        gaps = [(a[1], b[0]) for a, b in zip(s.windows, s.windows[1:], strict=False)] if s else []
        parts.append(f"{ln.name} down " + (", ".join(f"{a:g}-{b:g} s" for a, b in gaps) or "never"))
    return "; ".join(parts)


LINK_EVENTS = ("link_lost", "link_restored")


def _same_modules(a: msgs.WorldSnapshot | None, b: msgs.WorldSnapshot | None) -> bool:
    return (
        a is not None
        and b is not None
        and (msgspec.to_builtins(a.modules) == msgspec.to_builtins(b.modules))
    )


def _summary(
    dep: Deployment,
    console: Console,
    watched: int,
    reports: dict[str | None, Path],
    recording: Path | None,
    out: Path,
) -> int:
    import json

    from oos.ground.fleet_recording import verify_fleet

    tele = fleet_telemetry(recording) if recording and recording.exists() else {}
    ok = watched == 0
    console.print()
    console.print("[bold]summary[/bold]")
    for s in dep.servicers:
        w = tele.get(s, GroundWatcher())
        st = w.status
        rep = json.loads(reports[s].read_text()) if reports.get(s) and reports[s].exists() else {}
        after = w.worlds[-1].world if w.worlds else None
        truth = msgspec.convert(rep["world"], msgs.WorldSnapshot) if "world" in rep else None
        agree = _same_modules(truth, after)
        ground = [e.message for e in w.events if e.kind in LINK_EVENTS and "ground" in e.message]
        done = st is not None and st.state == msgs.ExecState.DONE
        ops, replans = len(rep.get("executed", [])), st.replans if st else 0
        tm = f"telemetry {len(w.seen)} messages, {len(w.gaps())} missing"
        console.print(f"  {s}: {st.state if st else 'no status'}, {ops} operators, {replans} "
                      f"replans; {tm}")  # fmt: skip
        console.print(f"    ground link seen onboard: {'; '.join(ground) or 'no blackout'}")
        console.print(f"    arm ground truth {'equals' if agree else 'DIFFERS FROM'} the model")
        ok = ok and done and agree and not w.gaps() and bool(ground)
    console.print(f"  fleet recording: {recording}; oos replay --verify of each executive in it:")
    verified = recording is not None and verify_fleet(
        recording, lambda t: console.print(f"    {t}")
    )
    console.print(f"  logs: {out / 'deploy' / 'logs'}")
    ok = ok and verified
    if not ok:
        raise CommandError(ExitCode.ERROR, f"the fleet did not end as expected; see {out}")
    return ExitCode.OK
