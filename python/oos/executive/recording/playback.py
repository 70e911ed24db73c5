"""`oos replay FILE`: republish a recording on Zenoh with its original timing, so that
`oos ground watch` or any subscriber sees it as if live.

`--rate` scales time, `--start/--end` (seconds from the first message) cut it, `--topics`
keeps topics containing one of the given words, `--loop` starts again at the end. From a
terminal, Enter pauses and resumes, and `s` then Enter steps one message while paused.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import zenoh

from oos.executive.recording.mcap_log import Record, read_all


class Keyboard:
    """Pause/step from stdin lines (only when stdin is a terminal)."""

    def __init__(self) -> None:
        self.paused = threading.Event()
        self.steps = 0
        if sys.stdin.isatty():
            threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in sys.stdin:
            if line.strip() == "s":
                self.steps += 1
            elif self.paused.is_set():
                self.paused.clear()
            else:
                self.paused.set()


def select(
    records: list[Record], start: float, end: float | None, topics: Sequence[str]
) -> list[Record]:
    """The records within [start, end] seconds of the first one whose topic matches."""
    if not records:
        return []
    t0 = records[0].log_time
    out = []
    for r in records:
        t = (r.log_time - t0) / 1e9
        if t < start or (end is not None and t > end):
            continue
        if topics and not any(word in r.topic for word in topics):
            continue
        if r.topic.startswith("exec/"):
            continue  # the executive's own inputs are for --verify, not for the wire
        out.append(r)
    return out


def play(
    session: zenoh.Session,
    path: Path,
    rate: float = 1.0,
    start: float = 0.0,
    end: float | None = None,
    topics: Sequence[str] = (),
    loop: bool = False,
) -> tuple[int, str | None]:
    """Publishes the selected records; returns how many, and a note if the file was cut short."""
    records, note = read_all(path)
    chosen = select(records, start, end, topics)
    publishers: dict[str, zenoh.Publisher] = {}
    keyboard = Keyboard()
    sent = 0
    while True:
        t_wall = time.monotonic()
        t_log = chosen[0].log_time if chosen else 0
        for r in chosen:
            if keyboard.paused.is_set():
                while keyboard.paused.is_set() and keyboard.steps == 0:
                    time.sleep(0.05)
                if keyboard.steps:
                    keyboard.steps -= 1
                t_wall, t_log = time.monotonic(), r.log_time
            due = t_wall + (r.log_time - t_log) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            pub = publishers.get(r.topic)
            if pub is None:
                pub = publishers[r.topic] = session.declare_publisher(
                    r.topic, congestion_control=zenoh.CongestionControl.BLOCK
                )
            pub.put(r.data)
            sent += 1
        if not loop:
            return sent, note
