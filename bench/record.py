"""Recorder benchmark: messages per second `oos record` sustains without loss, and the file
size per hour of a typical session.

A publisher process sends bursts of status-sized messages (a real `msgs.Status`, ~300 bytes)
at a set rate to a recorder process over loopback; the rate is raised until the file misses
messages. The size per hour is extrapolated from the demo's own telemetry rate.

Run: .venv/bin/python bench/record.py [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from oos.deploy.processes import endpoint, free_port, running_nodes
from oos.executive.recording.mcap_log import read_log

PUBLISHER = r"""
import sys, time, zenoh
from oos import msgs
from oos.msgs import keys
from oos.msgs.session import session_config
port, rate, count = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
fields = dict(time=time.time(), state=msgs.ExecState.EXECUTING, goal_id="exchange-1",
              step_index=3, step_total=32, replans=1, links={"arm-worker": "up", "ground": "up"},
              detail="executing step 4 of 32: pick M4 by -y")
with zenoh.open(session_config(listen=[f"tcp/127.0.0.1:{port}"])) as s:
    pub = s.declare_publisher(keys.tm_status(), congestion_control=zenoh.CongestionControl.BLOCK)
    time.sleep(3.0)  # the recorder connects
    t0 = time.perf_counter()
    for i in range(count):
        pub.put(msgs.encode(msgs.Status(seq=i, **fields)))
        due = t0 + (i + 1) / rate
        while time.perf_counter() < due:
            pass
    time.sleep(2.0)
"""


def trial(rate: float, count: int, tmp: Path) -> tuple[int, int]:
    port = free_port()
    out = tmp / f"rec-{int(rate)}.mcap"
    with running_nodes(tmp / "logs") as nodes:
        nodes.start(
            "record",
            ["record", "--out", str(out), "--connect", endpoint(port), "--no-ground-token"],
        )
        pub = subprocess.run(
            [sys.executable, "-c", PUBLISHER, str(port), str(rate), str(count)],
            timeout=120,
            check=True,
        )
        assert pub.returncode == 0
        time.sleep(1.0)
        nodes.stop("record")
    got = sum(1 for r in read_log(out) if r.topic.endswith("tm/status"))
    return got, out.stat().st_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    best = 0.0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for rate in (5_000, 10_000, 20_000, 30_000, 40_000):
            count = int(rate * 3)
            got, size = trial(rate, count, Path(tmp))
            rows.append({"rate": rate, "sent": count, "recorded": got, "bytes": size})
            print(f"{rate:>7} msg/s for 3 s: recorded {got}/{count} ({size / 1e6:.1f} MB)")
            if got == count:
                best = rate
            else:
                break
        per_msg = rows[0]["bytes"] / max(rows[0]["recorded"], 1)
    demo_rate = 12.0  # messages/s of tm/* in the demo (128 in ~10 s)
    per_hour = demo_rate * 3600 * per_msg
    print(f"sustained without loss: {best:.0f} msg/s (target >= 20,000)")
    print(
        f"file size per hour of a typical session (~{demo_rate:.0f} msg/s): {per_hour / 1e6:.1f} MB"
    )
    if args.json:
        print(
            json.dumps(
                {
                    "sustained_msgs_per_s": best,
                    "trials": rows,
                    "mb_per_hour": round(per_hour / 1e6, 2),
                }
            )
        )


if __name__ == "__main__":
    main()
