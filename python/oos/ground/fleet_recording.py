"""A fleet recording carries each executive's onboard recording, so that `oos replay
--verify` checks every executive's decisions from the one file.

`oos record --all` (or several `--servicer`) writes what reaches the ground under each
servicer's keys (`oos/<id>/...`). When it stops, it fetches every executive's onboard
recording (`oos ground fetch-log`, the same query) and appends it to the file: each onboard
record on `onboard/<id>/<its topic>` with its own log time (the executive's clock, exact),
and the onboard metadata as one JSON message on `onboard/<id>/metadata`. An executive that
cannot be reached then (a blackout, say) gets `onboard/<id>/missing` with the reason.

`onboard_part` writes one servicer's part back out as an onboard recording of its own,
which `oos replay --verify` reads as any other; `verify_fleet` does that for each.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import zenoh

from oos.executive.recording.mcap_log import McapLog, Record, metadata, read_all

if TYPE_CHECKING:
    from oos.security import Signer

PREFIX = "onboard"


def embed_onboard(
    log: McapLog, session: zenoh.Session, servicers: Iterable[str], signer: Signer | None = None
) -> list[str]:
    """Fetches each servicer's onboard recording (the query signed with `signer`) and
    appends it to `log`; returns a line per servicer saying what was added."""
    from oos.ground.station import StationError, fetch_log
    from oos.msgs import keys

    said = []
    for s in servicers:
        try:
            data = fetch_log(session, keys.namespace(s), timeout=10.0, signer=signer)
        except StationError as e:
            log.write(f"{PREFIX}/{s}/missing", json.dumps({"reason": str(e)}).encode(), 0)
            said.append(f"{s}: onboard recording not fetched ({e})")
            continue
        with tempfile.TemporaryDirectory() as tmp:
            part = Path(tmp) / "onboard.mcap"
            part.write_bytes(data)
            meta = metadata(part)
            records, _ = read_all(part)
        first = records[0].log_time if records else 0
        log.write(f"{PREFIX}/{s}/metadata", json.dumps(meta).encode(), first)
        for r in records:
            log.write(f"{PREFIX}/{s}/{r.topic}", r.data, r.log_time)
        said.append(f"{s}: onboard recording, {len(records)} messages")
    return said


def onboard_servicers(path: Path) -> dict[str, str | None]:
    """The servicers of a fleet recording: id -> None (its part is there) or why not."""
    records, _ = read_all(path)
    out: dict[str, str | None] = {}
    for r in records:
        parts = r.topic.split("/", 2)
        if len(parts) == 3 and parts[0] == PREFIX:
            if parts[2] == "metadata":
                out[parts[1]] = None
            elif parts[2] == "missing":
                out.setdefault(parts[1], str(json.loads(r.data).get("reason", "")))
    return out


def onboard_part(path: Path, servicer: str, out: Path) -> Path:
    """Writes servicer's onboard recording, as the executive wrote it, to `out`."""
    records, _ = read_all(path)
    prefix = f"{PREFIX}/{servicer}/"
    mine: list[Record] = [r for r in records if r.topic.startswith(prefix)]
    meta = next((json.loads(r.data) for r in mine if r.topic == prefix + "metadata"), None)
    if meta is None:
        raise ValueError(f"{path}: no onboard recording of {servicer} in this fleet recording")
    meta.pop("software_version", None)  # McapLog writes its own
    log = McapLog(out, {str(k): str(v) for k, v in meta.items()})
    try:
        for r in mine:
            topic = r.topic.removeprefix(prefix)
            if topic != "metadata":
                log.write(topic, r.data, r.log_time)
    finally:
        log.close()
    return out


def is_fleet_recording(path: Path) -> bool:
    """A ground recording that carries at least one servicer's onboard part."""
    return metadata(path).get("recorder") == "ground" and bool(onboard_servicers(path))


def verify_fleet(path: Path, say: Callable[[str], None] = print) -> bool:
    """`oos replay --verify` of every executive of a fleet recording; True if all agree."""
    from oos.executive.recording.verify import core_for, verify

    ok = True
    for s, missing in sorted(onboard_servicers(path).items()):
        if missing is not None:
            say(f"{s}: not verified: {missing}")
            ok = False
            continue
        with tempfile.TemporaryDirectory() as tmp:
            part = onboard_part(path, s, Path(tmp) / f"{s}.mcap")
            report = verify(part, core_for(part))
        what = "same decisions" if report.ok else f"DIVERGES at output {report.divergence}"
        say(f"{s}: {report.inputs} inputs, {report.outputs} outputs: {what}")
        ok = ok and report.ok
    return ok
