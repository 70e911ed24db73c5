"""The executive's onboard log (`oos exec --record FILE`): every input and every output.

Inputs go on `exec/in/<kind>` (what `oos replay --verify` feeds back to a fresh core);
outputs on the key expressions they went to (telemetry on `<ns>/tm/*`, commands on
`<ns>/arm/worker/cmd`, stops on `<ns>/arm/worker/stop`, state queries on
`exec/out/state_query`). Written as it happens, so blackout periods are complete onboard.

A recording is never overwritten: when the file exists (an executive restarted with the same
`--record`), the new run writes `<name>.1.mcap`, `<name>.2.mcap`, ... (the first free one;
`path` says which), so every run keeps its own complete recording.
"""

from __future__ import annotations

import logging
from pathlib import Path

from oos import kin_core
from oos.executive.node.inputs import Input
from oos.executive.recording.mcap_log import McapLog

log = logging.getLogger("oos.exec")


class OnboardLog:
    """A `Recorder` for the executive node, writing MCAP."""

    def __init__(self, path: Path, ns: str, metadata: dict[str, str]) -> None:
        self.path = free_path(path)
        if self.path != path:
            log.warning("%s exists: recording to %s", path, self.path)
        self.ns = ns
        self.log = McapLog(self.path, {"namespace": ns, **metadata})

    def input(self, item: Input) -> None:
        self.log.write(f"exec/in/{item.kind}", item.payload, log_ns(item.time))

    def output(self, topic: str, payload: bytes, now: float) -> None:
        self.log.write(topic, payload, log_ns(now))

    def snapshot(self) -> bytes:
        """The recording so far, flushed (no summary yet: readers read it as truncated)."""
        self.log.flush()
        return self.path.read_bytes()

    def close(self) -> None:
        self.log.close()


def log_ns(t: float) -> int:
    """A time of the executive's clock (whole microseconds) as an MCAP log time in ns, so
    that `log_ns(t) / 1e9 == t` and a replay sees the very time the executive saw."""
    return round(t * 1e6) * 1000


def free_path(path: Path) -> Path:
    """`path` if it does not exist, else the first free `<stem>.<n><suffix>`."""
    n = 0
    candidate = path
    while candidate.exists():
        n += 1
        candidate = path.with_name(f"{path.stem}.{n}{path.suffix}")
    return candidate


def scenario_metadata(
    scenario: Path, name: str, arm: kin_core.ArmFile, servicer: str
) -> dict[str, str]:
    """What a recording says about the run it holds (beside the software version): where
    the scenario was, and the very texts of the scenario and arm files it ran with, so that
    `oos replay --verify` needs neither file on the host that verifies."""
    return {"scenario": str(scenario.resolve()), "scenario_name": name,
            "arm_model_hash": arm.content_hash, "servicer_id": servicer,
            SCENARIO_TEXT: scenario.read_text(encoding="utf-8"),
            ARM_TEXT: arm.path.read_text(encoding="utf-8")}  # fmt: skip


SCENARIO_TEXT = "scenario_text"
"""Metadata key: the scenario file's text as the executive read it."""
ARM_TEXT = "arm_text"
"""Metadata key: the arm file's text (its content hash is `arm_model_hash`)."""
