"""One run of the fault campaign: the real processes under one fault mix, carried out.

Processes (`oos.deploy.processes`, each in its own process group, all stopped when the run
ends however it ends): the executive (`oos exec --state-db`), the arm stub (`oos sim --speed
0 --state-file`, which also listens on a port of its own so the run can ask it for the true
world), one `oos link` relay between the arm and the executive and one between the ground
and the executive, and a ground station in this process (campaign.station).

The goal goes out `Config.goal_at` s after the ground relay started (the relays' schedules
are written relative to that); timed faults follow at their offsets from it, numbered ones
when the stub reaches them. The run ends when the goal is over, every fault has been
carried out and every telecommand answered, or `Config.timeout` s after the goal; then
campaign.checks judges it.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import zenoh

from campaign import checks
from campaign.mix import Mix, malformed, oversized
from campaign.station import NS, Ground, Tc
from oos import msgs
from oos.deploy.processes import Nodes, endpoint, free_port, running_nodes
from oos.executive.domain.arm_files import kinematics_for
from oos.executive.scenario.goals import placement_message
from oos.executive.scenario.loader import load_scenario
from oos.ground.station import NoReply, Refused, query_status
from oos.msgs import keys
from oos.msgs.session import session_config
from oos.security import Signer
from oos.security.provision import Credentials, make_credentials
from oos.sim.link_cli import link_args


@dataclass
class Config:
    """Settings shared by every run of a campaign."""

    lease_ms: int = 500
    step_timeout: float = 5.0
    goal_at: float = 1.0
    """Seconds after the ground relay starts at which the goal is sent (its schedule and the
    arm relay's are written relative to that); later if the nodes are not up by then."""
    timeout: float = 20.0
    """Seconds after the goal a run may take before it counts as stuck."""
    startup_timeout: float = 30.0
    settle: float = 0.5
    env: dict[str, str] = field(default_factory=dict)


@dataclass
class Outcome:
    """What one run found."""

    index: int
    seed: str
    scenario: str
    faults: list[dict[str, Any]]
    state: str = "?"
    detail: str = ""
    replans: int = 0
    recover_s: float | None = None
    run_s: float = 0.0
    failures: list[dict[str, str]] = field(default_factory=list)
    harness: str | None = None
    """Set when the run itself broke (a node that never came up): not a finding."""
    notes: list[str] = field(default_factory=list)
    phases: dict[str, float] = field(default_factory=dict)
    """Seconds spent starting (to the goal), running (to the end), checking, stopping."""
    logs: str | None = None

    def fail(self, check: str, detail: str) -> None:
        self.failures.append({"check": check, "detail": detail})

    @property
    def clean(self) -> bool:
        return not self.failures and self.harness is None


class Hogs:
    """Busy processes that starve the CPU for a while."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen[bytes]] = []

    def start(self, n: int) -> None:
        for _ in range(n):
            self.procs.append(
                subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
            )

    def stop(self) -> None:
        for p in self.procs:
            with contextlib.suppress(ProcessLookupError):
                p.kill()
            p.wait(timeout=5)
        self.procs = []


def _terminate(nodes: Nodes, grace: float = 3.0) -> list[str]:
    """SIGTERM to every node at once; the names of those still running after `grace` s."""
    for child in nodes.children.values():
        if child.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(child.pid, signal.SIGTERM)
    end = time.monotonic() + grace
    while time.monotonic() < end and any(c.poll() is None for c in nodes.children.values()):
        time.sleep(0.02)
    return [name for name, c in nodes.children.items() if c.poll() is None]


INTERRUPTED = threading.Event()
"""Set to end every run at once (the campaign was interrupted): runs stop waiting, their
processes are stopped, and they are reported as harness errors."""

_CLOCK = re.compile(r"schedule clock starts at monotonic ([0-9.]+)")


def _relay_clock(nodes: Nodes, name: str) -> float | None:
    m = _CLOCK.search(nodes.log(name))
    return float(m.group(1)) if m else None


@dataclass
class _Timed:
    """An action of the run at `at` (monotonic), done once."""

    at: float
    what: str
    arg: Any = None
    done: bool = False


class Run:
    """One run: start, inject, watch, check. Use `run()` once."""

    def __init__(self, mix: Mix, work: Path, cfg: Config) -> None:
        self.mix = mix
        self.work = work
        self.cfg = cfg
        self.out = Outcome(
            mix.index, mix.seed, mix.scenario, [msgspec.to_builtins(f.__dict__) for f in mix.faults]
        )
        self.scenario = load_scenario(mix.scenario)
        self.goal_id = f"g{mix.index}"
        self.ports = {k: free_port() for k in ("exec", "arm_link", "ground_link", "inspect")}
        self.stop = threading.Event()
        self.tcs: list[Tc] = []
        self.threads: list[threading.Thread] = []
        self.fault_ends: list[float] = []
        self.abort: Tc | None = None
        keys_dir = work / "keys"
        self.creds = (
            Credentials(keys_dir) if (keys_dir / "ground").exists() else make_credentials(keys_dir)
        )

    # -- processes ---------------------------------------------------------------------
    def _exec_args(self) -> list[str]:
        return ["exec", "--scenario", self.mix.scenario, "--listen", endpoint(self.ports["exec"]),
                "--state-db", str(self.work / "exec.sqlite"), "--lease-ms", str(self.cfg.lease_ms),
                "--step-timeout", str(self.cfg.step_timeout),
                *self.creds.node_flags("exec")]  # fmt: skip

    def _sim_args(self) -> list[str]:
        return ["sim", "--scenario", self.mix.scenario, "--speed", "0",
                "--connect", endpoint(self.ports["arm_link"]),
                "--listen", endpoint(self.ports["inspect"]), "--lease-ms", str(self.cfg.lease_ms),
                "--report", str(self.work / "arm-report.json"),
                "--state-file", str(self.work / "arm-state.json"), "-v",
                *self.mix.sim_flags(), *self.creds.node_flags("sim")]  # fmt: skip

    def _link_args(self, name: str, kind: str) -> list[str]:
        schedule = self.work / f"{name}.yaml"
        schedule.write_text(json.dumps(self.mix.link_schedule(kind, self.cfg.goal_at)))
        return link_args(self.ports[name], self.ports["exec"], schedule)

    def run(self) -> Outcome:
        t_start = time.monotonic()
        self.work.mkdir(parents=True, exist_ok=True)
        hogs = Hogs()
        ground: Ground | None = None
        try:
            with running_nodes(self.work / "logs") as nodes:
                env = self.cfg.env
                nodes.start("exec", self._exec_args(), env)
                nodes.start("arm_link", self._link_args("arm_link", "arm_link_fade"), env)
                nodes.start("ground_link", self._link_args("ground_link", "ground_blackout"), env)
                nodes.start("sim", self._sim_args(), env)
                ground = Ground(
                    self.ports["ground_link"], self.cfg.lease_ms, self.creds.operator_key
                )
                tg = self._start(nodes, ground)
                if tg is not None:
                    self._phase("start", t_start)
                    self._watch(nodes, ground, hogs, tg)
                    self._phase("run", t_start)
                    self._finish(nodes, ground, tg)
                    self._phase("check", t_start)
                slow = _terminate(nodes)  # all at once; running_nodes then kills what is left
                if slow:
                    self.out.notes.append(f"still running 3 s after SIGTERM: {', '.join(slow)}")
        except Exception as e:  # the harness broke: say so, never hide it as a finding
            self.out.harness = f"{type(e).__name__}: {e}"
        finally:
            self.stop.set()
            hogs.stop()
            for t in self.threads:
                t.join(timeout=5)
            if ground is not None:
                ground.close()
        self._phase("stop", t_start)
        self.out.run_s = round(time.monotonic() - t_start, 2)
        return self.out

    def _phase(self, name: str, t_start: float) -> None:
        self.out.phases[name] = round(time.monotonic() - t_start - sum(self.out.phases.values()), 2)

    def _start(self, nodes: Nodes, ground: Ground) -> float | None:
        """Wait for the relays' clocks and the arm seen up; send the goal. Its time, or None."""
        end = time.monotonic() + self.cfg.startup_timeout
        clock = None
        while time.monotonic() < end:
            if INTERRUPTED.is_set():
                self.out.harness = "interrupted"
                return None
            ground.drain(None)
            clock = _relay_clock(nodes, "ground_link")
            st = ground.status
            if clock and st is not None and st.links.get("arm-worker") == msgs.LinkState.UP:
                self.out.notes.append(f"arm up {time.monotonic() - clock:.2f} s after the relay")
                break
            for name in ("exec", "sim", "arm_link", "ground_link"):
                if nodes.children[name].poll() is not None:
                    self.out.harness = f"{name} exited at start: {nodes.log(name)[-400:]}"
                    return None
            time.sleep(0.02)
        else:
            self.out.harness = "the executive never reported the arm up"
            return None
        assert clock is not None
        wait = clock + self.cfg.goal_at - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        else:
            self.out.notes.append(f"goal sent {-wait:.2f} s late")
        tg = time.monotonic()
        placements = tuple(placement_message(g) for g in self.scenario.goals)
        goal = msgs.Goal(id=self.goal_id, sender="campaign", placements=placements)
        self._send(Tc("goal", msgs.encode(goal), self.goal_id), ground)
        return tg

    def _send(self, tc: Tc, ground: Ground) -> None:
        self.tcs.append(tc)
        until = time.monotonic() + self.cfg.timeout + 10
        t = threading.Thread(
            target=tc.run, args=(ground.session, until, self.stop, ground.sign), daemon=True
        )
        self.threads.append(t)
        t.start()

    # -- the run -----------------------------------------------------------------------
    def _plan_actions(self, tg: float) -> list[_Timed]:
        acts = []
        for f in self.mix.faults:
            p = f.params
            if f.kind == "exec_kill":
                acts.append(_Timed(tg + p["at"], "kill", ("exec", p["restart_after"])))
            elif f.kind == "arm_crash" and p["how"] == "kill":
                acts.append(_Timed(tg + p["at"], "kill", ("sim", p["restart_after"])))
            elif f.kind == "cpu_starvation":
                acts.append(_Timed(tg + p["at"], "hogs", (p["processes"], p["seconds"])))
            elif f.kind == "oversized_tc":
                acts.append(_Timed(tg + p["at"], "tc", ("oversized", p["placements"])))
            elif f.kind == "malformed_tc":
                for name in p["payloads"]:
                    acts.append(_Timed(tg + p["at"], "tc", ("malformed", name)))
            elif f.kind == "tc_resend":
                acts.append(_Timed(tg + p["at"], "tc", ("resend", None)))
            elif f.kind in ("ground_blackout", "arm_link_fade"):
                self.fault_ends.append(tg + p["at"] + p["seconds"])
        return acts

    def _watch(self, nodes: Nodes, ground: Ground, hogs: Hogs, tg: float) -> None:
        acts = self._plan_actions(tg)
        restarts: dict[str, float] = {}
        hogs_until: float | None = None
        crash = self.mix.of("arm_crash")
        late_busy = self.mix.of("late_busy_abort")
        deadline = tg + self.cfg.timeout
        while time.monotonic() < deadline:
            if INTERRUPTED.is_set():
                raise RuntimeError("interrupted")
            now = time.monotonic()
            ground.drain(self.goal_id)
            for a in acts:
                if not a.done and now >= a.at:
                    a.done = True
                    hogs_until = self._act(a, nodes, ground, hogs, restarts) or hogs_until
            if hogs_until is not None and now >= hogs_until:
                hogs.stop()
                self.fault_ends.append(now)
                hogs_until = None
            if (
                crash is not None
                and "sim" not in restarts
                and nodes.children["sim"].poll() is not None
            ):
                restarts["sim"] = now + crash.params["restart_after"]  # the injected crash
                self.out.notes.append(f"sim exited with {nodes.children['sim'].returncode}")
            for name, at in list(restarts.items()):
                if now >= at:
                    nodes.stop(name)
                    nodes.start(
                        name,
                        self._exec_args() if name == "exec" else self._sim_args(),
                        self.cfg.env,
                    )
                    del restarts[name]
                    self.fault_ends.append(now)
                    if name == "exec":
                        ground.restarted()
                    if name == "sim":
                        crash = None  # once
            if late_busy is not None and self.abort is None and self._late_busy_seen():
                self.abort = Tc(
                    "abort",
                    msgs.encode(msgs.Abort(id=f"{self.goal_id}-abort")),
                    f"{self.goal_id}-abort",
                )
                self._send(self.abort, ground)
            if (
                ground.final_at is not None
                and all(a.done for a in acts)
                and not restarts
                and hogs_until is None
                and all(tc.done.is_set() for tc in self.tcs)
                and now >= max(self.fault_ends, default=0.0)
                and (late_busy is None or self.abort is not None or self._late_busy_never(tg))
            ):
                return
            time.sleep(0.02)
        self.out.notes.append(f"timed out {self.cfg.timeout:g} s after the goal")

    def _act(
        self, a: _Timed, nodes: Nodes, ground: Ground, hogs: Hogs, restarts: dict[str, float]
    ) -> float | None:
        if a.what == "kill":
            name, after = a.arg
            nodes.stop(name, sig=signal.SIGKILL)
            restarts[name] = time.monotonic() + after
        elif a.what == "hogs":
            n, seconds = a.arg
            hogs.start(n)
            return time.monotonic() + seconds
        elif a.what == "tc":
            kind, arg = a.arg
            if kind == "oversized":
                tid = f"{self.goal_id}-big"
                self._send(Tc(f"oversized {arg}", oversized(arg, tid), tid, 15.0), ground)
            elif kind == "malformed":
                self._send(Tc(f"malformed {arg}", malformed(arg), None), ground)
            else:
                goal = self.tcs[0]
                self._send(Tc("resend goal", goal.payload, goal.tc_id), ground)
        return None

    def _report(self) -> dict[str, Any]:
        try:
            data: dict[str, Any] = json.loads((self.work / "arm-report.json").read_text())
            return data
        except (OSError, ValueError):
            return {}

    def _late_busy_seen(self) -> bool:
        return bool(self._report().get("late_busy"))

    def _late_busy_never(self, tg: float) -> bool:
        """The late BUSY cannot come any more: the goal ended without reaching its command."""
        return time.monotonic() > tg + 3.0 and not self._late_busy_seen()

    # -- the end -----------------------------------------------------------------------
    def _finish(self, nodes: Nodes, ground: Ground, tg: float) -> None:
        end = time.monotonic() + self.cfg.settle
        while time.monotonic() < end:
            ground.drain(self.goal_id)
            time.sleep(0.02)
        final = self._final_status(ground)
        o = self.out
        if final is not None:
            o.state, o.detail, o.replans = str(final.state), final.detail, final.replans
        if ground.final_at is not None:
            last = max(self.fault_ends + self._stub_fault_times(), default=tg)
            o.recover_s = round(max(0.0, ground.final_at - last), 3)
        aborted = self.abort is not None and self.abort.code == "OK"
        report = self._report()
        checks.outcome(o, final, self.goal_id, aborted)
        kin = kinematics(self.mix.scenario)
        checks.truth(o, self._inspect(), report, self.scenario, kin, final)
        checks.telemetry(o, ground)
        checks.commands(o, report, self.abort)
        checks.telecommands(o, self.tcs)

    def _inspect(self) -> msgs.StateReply | None:
        """The arm's true world, asked directly on its own port (not through the executive),
        signed with the onboard key as the arm requires: the run is over by then, so its
        sequence numbers cannot crowd the executive's out of the arm's window."""
        conf = session_config(connect=[endpoint(self.ports["inspect"])], lease_ms=self.cfg.lease_ms)
        end = time.monotonic() + 10.0
        with (
            zenoh.open(conf) as s,
            Signer.from_key_file(
                self.creds.onboard_key, self.work / "inspect.seq.sqlite"
            ) as signer,
        ):
            while time.monotonic() < end:
                request = signer.sign_bytes(msgs.StateRequest(id="inspect"), NS)
                for r in s.get(keys.arm_state("worker", NS), payload=request, timeout=2.0):
                    if r.ok is not None:
                        return msgs.decode(r.ok.payload.to_bytes(), msgs.StateReply)
                time.sleep(0.2)
        return None

    def _final_status(self, ground: Ground) -> msgs.Status | None:
        """The executive's own answer to a status query (its telemetry's last word if it
        gives none within 6 s: noted)."""
        end, why = time.monotonic() + 6.0, ""
        while time.monotonic() < end:
            try:
                return query_status(ground.session, NS, timeout=3.0, signer=ground.signer)
            except (NoReply, Refused) as e:
                why = str(e)
                time.sleep(0.3)
        self.out.notes.append(f"status query: {why}; the last status received is used")
        return ground.status

    def _stub_fault_times(self) -> list[float]:
        """When the stub's numbered faults showed (true time -> monotonic)."""
        numbered = {f.params.get("command") for f in self.mix.faults if "command" in f.params}
        offset = time.monotonic() - time.time()
        out = []
        for c in self._report().get("commands", []):
            if c.get("n") in numbered and "t_end" in c:
                out.append(float(c["t_end"]) + offset)
        if self.abort is not None and self.abort.answers:
            out.append(self.abort.answers[0][0])
        return out


_KIN: dict[str, Any] = {}


def kinematics(scenario: str) -> Any:
    """The real kinematics of a scenario's arm (loaded once per process)."""
    if scenario not in _KIN:
        _KIN[scenario] = kinematics_for(load_scenario(scenario))
    return _KIN[scenario]
