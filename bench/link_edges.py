"""Link simulator benchmark: how close to its schedule `oos link` stops and starts forwarding.

A sender sends a 16-byte record (send time, number) every 2 ms through an `oos link`
process to a sink in this process, reconnecting at once whenever its connection is reset.
For every blackout of the schedule (a cut, a fade, a fade that ends with a reset) it finds,
from the outside:

- *stop*: the send time of the last record forwarded promptly (< 20 ms) before the blackout;
- *start*: the arrival time of the first record after it;

and compares both with the scheduled edges, on the machine's monotonic clock (the relay
prints where its schedule clock starts on it). The target is 50 ms; the sender's 2 ms
period bounds the resolution. It also counts what a fade held and delivered afterwards.

Run: .venv/bin/python bench/link_edges.py [--json] [--load N]
(`--load N`: N busy processes compete for the CPU meanwhile.)
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from oos.deploy.processes import free_port

RECORD = struct.Struct("!dQ")
PERIOD = 0.002
PROMPT = 0.02
TARGET_MS = 50.0
BLACKOUTS = [
    {"start": 1.0, "duration": 1.0, "down": "cut"},
    {"start": 3.0, "duration": 1.0, "down": "fade"},
    {"start": 5.0, "duration": 1.0, "down": "fade", "up": "reset"},
]
RUN_FOR = 7.0


class Sink:
    """Accepts connections and notes (send time, number, arrival time) of every record."""

    def __init__(self) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.got: list[tuple[float, int, float]] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        with contextlib.suppress(OSError):
            while True:
                conn, _ = self.server.accept()
                threading.Thread(target=self._read, args=(conn,), daemon=True).start()

    def _read(self, conn: socket.socket) -> None:
        buf = b""
        with conn, contextlib.suppress(OSError):
            while data := conn.recv(65536):
                now = time.monotonic()
                buf += data
                while len(buf) >= RECORD.size:
                    sent, n = RECORD.unpack_from(buf)
                    buf = buf[RECORD.size :]
                    self.got.append((sent, n, now))


def send(port: int, until: float, sent: list[float]) -> None:
    """One record every PERIOD s through the relay; reconnect at once after a reset."""
    sock: socket.socket | None = None
    n = 0
    while time.monotonic() < until:
        try:
            if sock is None:
                sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            t = time.monotonic()
            sock.sendall(RECORD.pack(t, n))
            sent.append(t)
            n += 1
        except OSError:
            if sock is not None:
                sock.close()
            sock = None
        time.sleep(PERIOD)
    if sock is not None:
        sock.close()


def measure(got: list[tuple[float, int, float]], t0: float) -> list[dict[str, object]]:
    """Observed stop and start of forwarding around every blackout, relative to t0."""
    rows = []
    for b in BLACKOUTS:
        t1, t2 = t0 + float(b["start"]), t0 + float(b["start"]) + float(b["duration"])
        mid = (t1 + t2) / 2
        prompt = [s for s, _, a in got if a - s < PROMPT and t1 - 0.5 < s < mid]
        after = [a for s, _, a in got if mid < a < t2 + 0.5]
        held = [n for s, n, a in got if t1 < s < t2 - 0.05 and a >= t2]
        stop = max(prompt) - t1 if prompt else float("nan")
        start = min(after) - t2 if after else float("nan")
        kind = str(b["down"]) + ("+reset" if b.get("up") == "reset" else "")
        rows.append(
            {
                "blackout": f"{b['start']:g}..{float(b['start']) + float(b['duration']):g} s",
                "edges": kind,
                "stop_ms": round(stop * 1000, 1),
                "start_ms": round(start * 1000, 1),
                "held_then_delivered": len(held),
                "ok": abs(stop) * 1000 <= TARGET_MS and abs(start) * 1000 <= TARGET_MS,
            }
        )
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    ap.add_argument("--load", type=int, default=0, metavar="N", help="N busy processes")
    args = ap.parse_args()
    sink = Sink()
    relay_port = free_port()
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.load)]
    with tempfile.TemporaryDirectory() as tmp:
        schedule = Path(tmp) / "edges.yaml"
        schedule.write_text(json.dumps({"blackouts": BLACKOUTS}))
        relay = subprocess.Popen(
            [sys.executable, "-m", "oos", "link", "--listen", str(relay_port), "--target",
             f"127.0.0.1:{sink.port}", "--schedule", str(schedule)],
            stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        lines: list[str] = []
        try:
            assert relay.stdout is not None
            for line in relay.stdout:
                lines.append(line)
                if m := re.search(r"schedule clock starts at monotonic ([0-9.]+)", line):
                    t0 = float(m.group(1))
                    break
            else:
                raise RuntimeError("the relay did not start: " + "".join(lines))
            reader = threading.Thread(target=lambda: lines.extend(relay.stdout or ()))
            reader.start()
            sent: list[float] = []
            send(relay_port, t0 + RUN_FOR, sent)
            time.sleep(0.2)
        finally:
            relay.terminate()
            relay.wait(timeout=10)
            for p in busy:
                p.kill()
                p.wait()
        reader.join(timeout=5)
    rows = measure(sink.got, t0)
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print(f"records sent {len(sent)}, received {len(sink.got)}, busy processes {args.load}")
        print(f"{'blackout':<12} {'edges':<12} {'stop ms':>8} {'start ms':>9} {'held':>5}  ok")
        for r in rows:
            print(
                f"{r['blackout']:<12} {r['edges']:<12} {r['stop_ms']:>8} {r['start_ms']:>9} "
                f"{r['held_then_delivered']:>5}  {'yes' if r['ok'] else 'NO'}"
            )
        print("relay log:")
        print("".join("  " + x for x in lines if "late" in x), end="")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
