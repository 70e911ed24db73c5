"""`oos replay --verify`: re-run the executive offline on a recording's inputs and check that
it decides the same: the same plans, the same command stream, the same telemetry.

The recording (`oos exec --record`) holds every input in the order the executive took it
(`exec/in/*`) and every output after it. A fresh `ExecutiveCore` built from the same
scenario and arm is fed the inputs through `executive.node.inputs.feed`, the function the
node itself uses; its outputs must match the recorded ones one by one. The planner's own
wall time (`planner.time_ms` of a plan) is measured, not decided, and is not compared.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oos.executive.domain.kinematics import Kinematics
from oos.executive.node.core import ExecutiveCore
from oos.executive.node.decider import output_record
from oos.executive.node.inputs import Input, feed
from oos.executive.recording.mcap_log import Record, TruncatedLog, metadata, read_log
from oos.msgs import keys


@dataclass
class Divergence:
    """Where the replay first decided differently, with the input that led there."""

    index: int
    recorded: str
    replayed: str
    after_input: str


@dataclass
class VerifyReport:
    inputs: int = 0
    outputs: int = 0
    plans: int = 0
    commands: int = 0
    divergence: Divergence | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.divergence is None


def _normal(topic: str, data: bytes) -> str:
    """An output as text for comparison (plan wall time zeroed)."""
    obj: Any = json.loads(data)
    if topic.endswith("tm/plan") and isinstance(obj, dict):
        obj.get("planner", {})["time_ms"] = 0
    return f"{topic} {json.dumps(obj, sort_keys=True)}"


def verify(path: Path, core: ExecutiveCore) -> VerifyReport:
    """Feeds the recorded inputs to `core` (fresh, from the recording's scenario) and compares."""
    meta = metadata(path)
    ns = meta.get("namespace", keys.DEFAULT_NS)
    report = VerifyReport()
    records: list[Record] = list(read_log(path))
    recorded = [(r.topic, r.data) for r in records if not r.topic.startswith("exec/in/")]
    replayed: list[tuple[str, bytes]] = []
    last_input = "start of the recording"
    produced_after: list[str] = []  # the input that preceded each replayed output
    for r in records:
        if not r.topic.startswith("exec/in/"):
            continue
        item = Input(r.topic.removeprefix("exec/in/"), r.log_time / 10**9, r.data)  # exact
        report.inputs += 1
        last_input = (
            f"{item.kind} at {item.time:.3f}: {item.payload[:160].decode(errors='replace')}"
        )
        outs, _ = feed(core, item)
        for o in outs:
            replayed.append(output_record(o, ns))
            produced_after.append(last_input)
    report.outputs = len(recorded)
    report.plans = sum(1 for t, _ in recorded if t.endswith("tm/plan"))
    report.commands = sum(1 for t, _ in recorded if t.endswith("/cmd"))
    for i in range(max(len(recorded), len(replayed))):
        a = _normal(*recorded[i]) if i < len(recorded) else "<recording ends>"
        b = _normal(*replayed[i]) if i < len(replayed) else "<replay ends>"
        if a != b:
            report.divergence = Divergence(
                i, a, b, produced_after[i] if i < len(produced_after) else last_input
            )
            break
    return report


def core_for(path: Path, kinematics: Kinematics | None = None) -> ExecutiveCore:
    """A fresh core as the recorded executive started: same scenario, arm and settings."""
    from oos.executive.domain.arm_files import kinematics_for
    from oos.executive.scenario.loader import load_scenario

    meta = metadata(path)
    if "scenario" not in meta:
        raise ValueError(f"{path}: not an onboard recording of `oos exec --record` (no scenario)")
    if _restored(path, meta):
        raise ValueError(
            f"{path}: the executive resumed from a state file; verify needs a run from its scenario"
        )
    scenario = load_scenario(meta["scenario"])
    kin = kinematics or kinematics_for(scenario)
    return ExecutiveCore(scenario.state, kin, scenario.name, float(meta.get("step_timeout", "30")))


def _restored(path: Path, meta: dict[str, str]) -> bool:
    """Did the recorded executive resume from a state file? Its start input says so (a state
    file that existed but was set aside was not resumed); older recordings have only the
    metadata."""
    try:
        for r in read_log(path):
            if r.topic == "exec/in/start":
                return bool(json.loads(r.data or b"{}").get("restored", False))
    except TruncatedLog:
        pass
    return meta.get("restored") == "yes"
