"""MCAP files of oos: one channel per topic, JSON messages, the msgs JSON Schemas registered.

`McapLog` writes (thread-safe; the Zenoh node and its callbacks may both write); `read_log`
reads back in log-time order and, for a truncated file, yields everything before the cut and
then says where it stopped (`TruncatedLog`).
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import foxglove
from foxglove.mcap import MCAPWriteOptions
from mcap.exceptions import McapError
from mcap.reader import make_reader

from oos import __version__ as VERSION
from oos.executive.recording.foxglove_scene import FoxgloveMirror

SCHEMAS = Path(str(files("oos.msgs") / "schemas"))
# Topic suffix -> schema file (msgs/schemas); inputs of the executive have their own names.
TOPIC_SCHEMAS = {
    "tm/status": "tm_status",
    "tm/plan": "tm_plan",
    "tm/event": "tm_event",
    "tm/world": "tm_world",
    "tc": "tc",
    "arm/worker/cmd": "arm_cmd",
    "arm/worker/feedback": "arm_feedback",
    "arm/worker/state": "arm_state",
    "exec/in/tc": "tc",
    "exec/in/feedback": "arm_feedback",
    "exec/in/state": "arm_state",
}
GENERIC_SCHEMA = {"type": "object", "description": "an oos record (see executive.node.inputs)"}


class TruncatedLog(ValueError):
    """A log that ends in the middle of a record: everything before `messages` was read."""

    def __init__(self, path: Path, messages: int, why: str) -> None:
        super().__init__(f"{path}: truncated or damaged after {messages} messages ({why})")
        self.messages = messages


@dataclass(frozen=True)
class Record:
    """One message of a log."""

    topic: str
    log_time: int  # ns since the UNIX epoch
    data: bytes

    def json(self) -> object:
        return json.loads(self.data)


def _schema_for(topic: str) -> tuple[str, bytes]:
    for suffix, name in TOPIC_SCHEMAS.items():
        if topic.endswith(suffix):
            return name, (SCHEMAS / f"{name}.json").read_bytes()
    return "oos.record", json.dumps(GENERIC_SCHEMA).encode()


class McapLog:
    """An MCAP file being written (foxglove-sdk's writer, so Foxglove's own messages can share
    the file: `mirror` logs world telemetry as a 3D scene and events as a log); `close()`
    writes its summary and index."""

    def __init__(self, path: Path, metadata: dict[str, str], edge: float = 0.40) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.context = foxglove.Context()
        # Small chunks: a recorder that dies loses at most the last one (read_log reads the rest).
        options = MCAPWriteOptions(compression=None, chunk_size=16 * 1024)
        self._writer = foxglove.open_mcap(
            str(path), allow_overwrite=True, context=self.context, writer_options=options
        )
        self._writer.write_metadata("oos", {"software_version": VERSION, **metadata})
        self.mirror = FoxgloveMirror(self.context, edge)
        self._channels: dict[str, foxglove.Channel] = {}
        self._lock = threading.Lock()
        self.count = 0

    def write(self, topic: str, data: bytes, log_ns: int) -> None:
        """Adds one JSON message on `topic` (a channel is created the first time); world
        telemetry and events are also mirrored as Foxglove scene and log messages."""
        with self._lock:
            channel = self._channels.get(topic)
            if channel is None:
                name, schema = _schema_for(topic)
                channel = foxglove.Channel(
                    topic,
                    message_encoding="json",
                    context=self.context,
                    schema=foxglove.Schema(name=name, encoding="jsonschema", data=schema),
                )
                self._channels[topic] = channel
            channel.log(data, log_time=log_ns)
            self.count += 1
            self.mirror.take(topic, data, log_ns)

    def flush(self) -> None:
        with self._lock:
            self._writer.flush()

    def close(self) -> None:
        with self._lock:
            self._writer.close()


MAGIC = b"\x89MCAP0\r\n"


class NotMcap(ValueError):
    """A path that is not an MCAP file at all (missing, a directory, empty, another format)."""


def check_mcap(path: Path) -> None:
    """Raises `NotMcap` saying what `path` is instead, if it is not an MCAP file."""
    if not path.exists():
        raise NotMcap(f"{path}: no such file")
    if path.is_dir():
        raise NotMcap(f"{path}: not an MCAP file (a directory)")
    try:
        with open(path, "rb") as f:
            head = f.read(len(MAGIC))
    except OSError as e:
        raise NotMcap(f"{path}: cannot read: {e.strerror or e}") from None
    if not head:
        raise NotMcap(f"{path}: not an MCAP file (empty)")
    if head != MAGIC:
        raise NotMcap(
            f"{path}: not an MCAP file (starts with {head!r}, an MCAP file with {MAGIC!r})"
        )


def metadata(path: Path) -> dict[str, str]:
    """The `oos` metadata record of a log (empty when there is none).

    Read front to back, record by record (the writers put it before the first message), so
    a cut file without its summary still has it."""
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader

    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Metadata) and rec.name == "oos":
                    return dict(rec.metadata)
        except (McapError, EOFError, ValueError, AssertionError):
            pass
    return {}


def read_log(path: Path) -> Iterator[Record]:
    """Every record in log-time order (the order written, for a file without a summary).

    A truncated file (a recorder that died) has no summary: it is read front to back, every
    complete record is yielded, and then `TruncatedLog` is raised.
    """
    check_mcap(path)
    count = 0
    with open(path, "rb") as f:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except (McapError, EOFError, ValueError):
            summary = None
        try:
            if summary is not None:
                messages = reader.iter_messages(log_time_order=True)
            else:
                f.seek(0)
                from mcap.reader import NonSeekingReader

                messages = NonSeekingReader(f).iter_messages(log_time_order=False)
            for _schema, channel, message in messages:
                if channel.message_encoding == "json":  # Foxglove's own messages are for Foxglove
                    count += 1
                    yield Record(channel.topic, message.log_time, message.data)
        except (McapError, EOFError, ValueError, AssertionError) as e:
            raise TruncatedLog(path, count, f"{type(e).__name__}: {e}") from e
        if summary is None:
            raise TruncatedLog(path, count, "no summary section")


def read_all(path: Path) -> tuple[list[Record], str | None]:
    """Every readable record, and why the file ended early (None for a whole file)."""
    out: list[Record] = []
    try:
        for r in read_log(path):
            out.append(r)
    except TruncatedLog as e:
        return out, str(e)
    return out, None
