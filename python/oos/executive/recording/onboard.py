"""The executive's onboard log (`oos exec --record FILE`): every input and every output.

Inputs go on `exec/in/<kind>` (what `oos replay --verify` feeds back to a fresh core);
outputs on the key expressions they went to (telemetry on `<ns>/tm/*`, commands on
`<ns>/arm/worker/cmd`, state queries on `exec/out/state_query`). Written as it happens, so
blackout periods are complete onboard.
"""

from __future__ import annotations

from pathlib import Path

from oos import kin_core
from oos.executive.node.inputs import Input
from oos.executive.recording.mcap_log import McapLog


class OnboardLog:
    """A `Recorder` for the executive node, writing MCAP."""

    def __init__(self, path: Path, ns: str, metadata: dict[str, str]) -> None:
        self.path = path
        self.ns = ns
        self.log = McapLog(path, {"namespace": ns, **metadata})

    def input(self, item: Input) -> None:
        self.log.write(f"exec/in/{item.kind}", item.payload, int(item.time * 1e9))

    def output(self, topic: str, payload: bytes, now: float) -> None:
        self.log.write(topic, payload, int(now * 1e9))

    def snapshot(self) -> bytes:
        """The recording so far, flushed (no summary yet: readers read it as truncated)."""
        self.log.flush()
        return self.path.read_bytes()

    def close(self) -> None:
        self.log.close()


def scenario_metadata(
    scenario: Path, name: str, arm: kin_core.ArmFile, servicer: str
) -> dict[str, str]:
    """What a recording says about the run it holds (beside the software version)."""
    return {"scenario": str(scenario.resolve()), "scenario_name": name,
            "arm_model_hash": arm.content_hash, "servicer_id": servicer}  # fmt: skip
