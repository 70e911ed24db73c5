"""The executive's onboard log (`oos exec --record FILE`): every input and every output.

Inputs go on `exec/in/<kind>` (what `oos replay --verify` feeds back to a fresh core);
outputs on the key expressions they went to (telemetry on `<ns>/tm/*`, commands on
`<ns>/arm/worker/cmd`, state queries on `exec/out/state_query`). Written as it happens, so
blackout periods are complete onboard.
"""

from __future__ import annotations

from pathlib import Path

import msgs
from executive.node.core import Dispatch, Output, Publish
from executive.node.executive_node import output_key
from executive.node.inputs import Input
from executive.recording.mcap_log import McapLog
from msgs import keys


class OnboardLog:
    """A `Recorder` for the executive node, writing MCAP."""

    def __init__(self, path: Path, ns: str, metadata: dict[str, str]) -> None:
        self.path = path
        self.ns = ns
        self.log = McapLog(path, {"namespace": ns, **metadata})

    def input(self, item: Input) -> None:
        self.log.write(f"exec/in/{item.kind}", item.payload, int(item.time * 1e9))

    def output(self, o: Output, now: float) -> None:
        t = int(now * 1e9)
        if isinstance(o, Dispatch):
            self.log.write(keys.arm_cmd("worker", self.ns), msgs.encode(o.command), t)
        elif isinstance(o, Publish):
            self.log.write(output_key(o.message, self.ns), msgs.encode(o.message), t)
        else:
            self.log.write("exec/out/state_query", b"{}", t)

    def snapshot(self) -> bytes:
        """The recording so far, flushed (no summary yet: readers read it as truncated)."""
        self.log.flush()
        return self.path.read_bytes()

    def close(self) -> None:
        self.log.close()
