"""`oos replay --verify`: re-run the executive offline on a recording's inputs and check that
it decides the same: the same plans, the same command stream, the same telemetry.

The recording (`oos exec --record`) holds every input in the order the executive took it
(`exec/in/*`) and every output after it. A fresh `ExecutiveCore` built from the same
scenario and arm is fed the inputs through `executive.node.inputs.feed`, the function the
node itself uses; its outputs must match the recorded ones one by one. The planner's own
wall times (`planner.time_ms` and `motion_ms` of a plan) are measured, not decided, and are
not compared.

The scenario and the arm come from the recording itself (the texts `oos exec --record`
carries in its metadata, the arm checked against the recorded content hash), so a recording
verifies on any host; a recording without them (older ones) names the scenario file by
path, read from the host. A cut recording (no summary: the executive killed, a partial
download) is verified up to its last complete record.

The authentication verdicts are decisions too: each telecommand and query of a recording
with authentication is judged again (`auth_replay`), the verdict compared with the recorded
one (`exec/auth`, by everything but its message text) like any output, and only the
telecommands the replay accepts reach the core.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from oos.executive.domain.kinematics import Kinematics
from oos.executive.node.core import ExecutiveCore
from oos.executive.node.decider import output_record
from oos.executive.node.inputs import Input, feed
from oos.executive.node.tc_auth import ON_TC, QUERY_KINDS, VERDICT_TOPIC, judge, verdict_record
from oos.executive.recording.auth_replay import RecordedVerifier, replay_verifier
from oos.executive.recording.mcap_log import Record, TruncatedLog, metadata, read_all, read_log
from oos.executive.recording.onboard import ARM_TEXT, SCENARIO_TEXT
from oos.executive.scenario.loader import Scenario
from oos.msgs import keys


class RecordingError(ValueError):
    """A recording that cannot be verified as it is (no scenario, an arm whose content hash is
    not the recorded one, ...): the message names the file and why."""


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
    cut: str | None = None
    """Why the recording ends early (None for a whole file): only what is there is compared."""
    span: float = 0.0
    """Seconds from the first record to the last one read."""
    verdicts: int = 0
    """Authentication verdicts re-derived (telecommands and queries)."""
    auth: str = ""
    """How the verdicts were checked (MACs re-checked or taken as recorded); empty for a
    recording without authentication."""

    @property
    def ok(self) -> bool:
        return self.divergence is None


def _normal(topic: str, data: bytes) -> str:
    """An output as text for comparison (plan wall time zeroed, a verdict's message text
    left out: the code, SPI, sequence number, role and action are the decision)."""
    obj: Any = json.loads(data)
    if topic.endswith("tm/plan") and isinstance(obj, dict):
        obj.get("planner", {})["time_ms"] = 0
        if "motion_ms" in obj.get("planner", {}):
            obj["planner"]["motion_ms"] = 0
    if topic == VERDICT_TOPIC and isinstance(obj, dict):
        obj.pop("message", None)
    return f"{topic} {json.dumps(obj, sort_keys=True)}"


def verify(path: Path, core: ExecutiveCore, key_sources: Sequence[Path] = ()) -> VerifyReport:
    """Feeds the recorded inputs to `core` (fresh, from the recording's scenario) and compares.

    `key_sources` (key files or directories) are the keys to re-check the MACs of the
    recorded telecommands with; without them the recorded MAC outcomes are taken."""
    meta = metadata(path)
    ns = meta.get("namespace", keys.DEFAULT_NS)
    report = VerifyReport()
    records: list[Record]
    records, report.cut = read_all(path)
    if records:
        report.span = (records[-1].log_time - records[0].log_time) / 1e9
    recorded = [(r.topic, r.data) for r in records if not r.topic.startswith("exec/in/")]
    replayed: list[tuple[str, bytes]] = []
    last_input = "start of the recording"
    produced_after: list[str] = []  # the input that preceded each replayed output
    gate: _ReplayGate | None = None
    for i, r in enumerate(records):
        if not r.topic.startswith("exec/in/"):
            continue
        item = Input(r.topic.removeprefix("exec/in/"), r.log_time / 10**9, r.data)  # exact
        report.inputs += 1
        last_input = (
            f"{item.kind} at {item.time:.3f}: {item.payload[:160].decode(errors='replace')}"
        )
        if item.kind == "start":
            gate = _ReplayGate.of_start(item.payload, ns, key_sources, str(path))
        if gate is not None and (item.kind == ON_TC or item.kind in QUERY_KINDS):
            following = records[i + 1] if i + 1 < len(records) else None
            said = following.data if following and following.topic == VERDICT_TOPIC else None
            verdict = gate.judge(item, said)
            replayed.append((VERDICT_TOPIC, verdict))
            produced_after.append(last_input)
            report.verdicts += 1
            if item.kind != ON_TC or json.loads(verdict)["code"] != "OK":
                continue  # a query, or a refused telecommand: nothing for the core
        elif item.kind in QUERY_KINDS:
            continue
        outs, _ = feed(core, item)
        for o in outs:
            replayed.append(output_record(o, ns))
            produced_after.append(last_input)
    if gate is not None:
        report.auth = gate.describe()
    report.outputs = len(recorded)
    report.plans = sum(1 for t, _ in recorded if t.endswith("tm/plan"))
    report.commands = sum(1 for t, _ in recorded if t.endswith("/cmd"))
    # A cut file lacks the outputs of its last inputs: the replay may go further than it.
    compared = len(recorded) if report.cut else max(len(recorded), len(replayed))
    for i in range(compared):
        a = _normal(*recorded[i]) if i < len(recorded) else "<recording ends>"
        b = _normal(*replayed[i]) if i < len(replayed) else "<replay ends>"
        if a != b:
            report.divergence = Divergence(
                i, a, b, produced_after[i] if i < len(produced_after) else last_input
            )
            break
    return report


class _ReplayGate:
    """The recorded executive's gate, re-built from its start snapshot."""

    def __init__(self, ns: str, verifier: RecordedVerifier | None, insecure: bool) -> None:
        self.ns = ns
        self.verifier = verifier
        self.insecure = insecure

    @classmethod
    def of_start(
        cls, payload: bytes, ns: str, key_sources: Sequence[Path], where: str
    ) -> _ReplayGate | None:
        """None for a recording without authentication (none was checked, or an older one)."""
        snapshot = json.loads(payload or b"{}").get("auth")
        if not isinstance(snapshot, dict):
            return None
        verifier = replay_verifier(snapshot, key_sources, where)
        return cls(ns, verifier, bool(snapshot.get("insecure", False)))

    def judge(self, item: Input, recorded: bytes | None) -> bytes:
        """The verdict record the executive should have written for `item`."""
        if self.verifier is not None:
            self.verifier.now = item.time
            self.verifier.recorded = json.loads(recorded) if recorded else None
        verdict = judge(item.kind, item.payload, self.ns, self.verifier, self.insecure)
        return verdict_record(item.kind, verdict)

    def describe(self) -> str:
        v = self.verifier
        mode = "insecure (unsigned telecommands accepted)" if self.insecure else "signed"
        if v is None:
            return f"authentication: {mode}, no signatures checked onboard"
        if v.macs_taken:
            return (
                f"authentication: {mode}; windows and roles re-derived; {v.macs_taken} MACs "
                f"NOT re-checked (no key given: --keys DIR), taken as recorded"
                + (f", {v.macs_checked} re-checked" if v.macs_checked else "")
            )
        return f"authentication: {mode}; windows, roles and {v.macs_checked} MACs re-checked"


def core_for(path: Path, kinematics: Kinematics | None = None) -> ExecutiveCore:
    """A fresh core as the recorded executive started: same scenario, arm and settings."""
    from oos.executive.domain.arm_files import kinematics_for

    meta = metadata(path)
    if "scenario" not in meta:
        raise RecordingError(
            f"{path}: not an onboard recording of `oos exec --record` (no scenario)"
        )
    if _restored(path, meta):
        raise RecordingError(
            f"{path}: the executive resumed from a state file; verify needs a run from its scenario"
        )
    with tempfile.TemporaryDirectory(prefix="oos-verify-") as tmp:
        scenario = recorded_scenario(path, meta, Path(tmp))
        if kinematics is None:
            check_arm(path, meta, scenario.arm, ARM_TEXT in meta)
            kinematics = kinematics_for(scenario)
    return ExecutiveCore(
        scenario.state, kinematics, scenario.name, float(meta.get("step_timeout", "30")),
        insecure=meta.get("insecure") == "yes",
    )  # fmt: skip


def recorded_scenario(path: Path, meta: dict[str, str], tmp: Path) -> Scenario:
    """The scenario the recording ran: parsed from the text it carries, its `arm:` replaced
    by the carried arm text (written to `tmp`); else, for a recording without them, the
    scenario file it names, read from this host."""
    import yaml

    from oos.executive.scenario.loader import load_scenario, parse_scenario

    text = meta.get(SCENARIO_TEXT)
    if text is None:
        try:
            return load_scenario(meta["scenario"])
        except ValueError as e:
            raise RecordingError(
                f"{path}: carries no copy of its scenario (an older recording), and its file "
                f"cannot be used here: {e}"
            ) from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise RecordingError(f"{path}: the scenario it carries is not valid YAML: {e}") from None
    arm_text = meta.get(ARM_TEXT)
    if arm_text is not None and isinstance(doc, dict):
        arm = tmp / "arm.yaml"
        arm.write_text(arm_text, encoding="utf-8")
        doc["arm"] = str(arm)
    try:
        return parse_scenario(doc, meta["scenario"])
    except ValueError as e:
        raise RecordingError(f"{path}: the scenario it carries: {e}") from None


def check_arm(path: Path, meta: dict[str, str], arm_path: Path, carried: bool) -> None:
    """The arm about to be used must have the content hash the recording names."""
    from oos import kin_core

    recorded = meta.get("arm_model_hash")
    try:
        arm = kin_core.load_arm(arm_path)
    except ValueError as e:
        what = "the arm it carries" if carried else "its arm file"
        raise RecordingError(f"{path}: {what} cannot be used: {e}") from None
    if recorded is None or arm.content_hash == recorded:
        return
    if carried:
        raise RecordingError(
            f"{path}: the arm it carries has content hash {arm.content_hash[:16]}..., the "
            f"recording names {recorded[:16]}... (arm_model_hash): the recording was altered"
        )
    raise RecordingError(
        f"{path}: the arm file {arm_path} has content hash {arm.content_hash[:16]}... here, the "
        f"recording ran with {recorded[:16]}... (arm_model_hash): not the arm it ran with"
    )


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
