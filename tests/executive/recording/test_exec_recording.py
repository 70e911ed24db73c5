"""Onboard recording (MCAP) of a real run with a failure and a blackout, and its replay."""

from __future__ import annotations

import json
import time
from pathlib import Path

import jsonschema
import msgspec
import pytest
from mcap.reader import make_reader

from oos import msgs
from oos.cli.main import main
from oos.executive.recording.mcap_log import McapLog, TruncatedLog, metadata, read_log
from oos.executive.recording.verify import core_for, verify

TYPES: dict[str, type] = {
    "tm_status": msgs.Status,
    "tm_plan": msgs.Plan,
    "tm_event": msgs.Event,
    "tm_world": msgs.WorldTelemetry,
    "arm_cmd": msgs.ArmCommand,
    "arm_feedback": msgs.ArmFeedback,
    "arm_state": msgs.StateReply,
    "tc": msgs.Goal,
}


def test_verify_passes_on_the_recorded_run(recording: Path) -> None:
    report = verify(recording, core_for(recording))
    assert report.ok, report.divergence
    assert report.plans == 2 and report.commands > 10  # the replan after the failure is in it


def test_altered_feedback_fails_verification_naming_the_divergence(
    recording: Path, tmp_path: Path
) -> None:
    records = list(read_log(recording))
    altered = tmp_path / "altered.mcap"
    log = McapLog(
        altered, {k: v for k, v in metadata(recording).items() if k != "software_version"}
    )
    changed = False
    for r in records:
        data = r.data
        if not changed and r.topic == "exec/in/feedback":
            fb = json.loads(data)
            if fb["status"] == "succeeded":  # the arm now says the first success failed
                fb.update(status="failed", code="EXECUTION_ERROR", message="altered")
                data, changed = json.dumps(fb).encode(), True
        log.write(r.topic, data, r.log_time)
    log.close()
    assert changed
    report = verify(altered, core_for(altered))
    assert not report.ok
    assert report.divergence is not None
    assert (
        "feedback" in report.divergence.after_input and "altered" in report.divergence.after_input
    )
    assert main(["replay", "--verify", str(altered)]) == 1


def test_file_passes_the_mcap_reader_with_summary_and_schemas(recording: Path) -> None:
    with open(recording, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.chunk_indexes  # indexed
        count = 0
        foxglove_schemas = set()
        validators: dict[int, jsonschema.Draft202012Validator] = {}
        for schema, channel, message in reader.iter_messages():
            count += 1
            assert schema is not None
            if channel.message_encoding != "json":  # Foxglove's 3D scene and log, for Foxglove
                foxglove_schemas.add(schema.name)
                continue
            assert schema.encoding == "jsonschema"
            validator = validators.setdefault(
                schema.id, jsonschema.Draft202012Validator(json.loads(schema.data))
            )
            validator.validate(json.loads(message.data))  # the channel's schema validates it
            if schema.name in TYPES:  # and it decodes as its type
                target = msgs.Telecommand if schema.name == "tc" else TYPES[schema.name]
                msgspec.json.decode(message.data, type=target)
        assert count == summary.statistics.message_count
        assert foxglove_schemas == {"foxglove.SceneUpdate", "foxglove.Log"}
    meta = metadata(recording)
    assert {"software_version", "scenario", "arm_model_hash", "servicer_id"} <= set(meta)


def test_truncated_file_is_reported_and_everything_before_the_cut_is_read(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cut = tmp_path / "cut.mcap"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    got = []
    with pytest.raises(TruncatedLog) as e:
        for r in read_log(cut):
            got.append(r)
    assert len(got) > 20 and e.value.messages == len(got)
    assert main(["replay", "--summary", str(cut), "--out", str(tmp_path / "t.png")]) == 0
    assert "truncated" in capsys.readouterr().out
    assert (tmp_path / "t.png").exists()
    import zenoh

    from oos.executive.recording.playback import play
    from oos.msgs.session import session_config

    with zenoh.open(session_config()) as session:  # what is before the cut still plays
        sent, note = play(session, cut, rate=1000.0)
    assert sent > 0 and note is not None and "truncated" in note


def test_playback_delivers_every_message_in_order(recording: Path) -> None:
    """`oos replay FILE` to a subscriber in another session: all tm/* messages, in order."""
    import zenoh

    from oos.deploy.processes import endpoint, free_port
    from oos.executive.recording.playback import play, select
    from oos.msgs import keys
    from oos.msgs.session import session_config

    expected = [r.data for r in select(list(read_log(recording)), 0.0, None, ["tm/"])]
    assert len(expected) > 50
    port = free_port()
    got: list[bytes] = []
    with zenoh.open(session_config(listen=[endpoint(port)])) as listener:
        sub = listener.declare_subscriber(keys.all_tm(), zenoh.handlers.FifoChannel(100_000))
        with zenoh.open(session_config(connect=[endpoint(port)])) as player:
            time.sleep(1.0)  # let the subscription reach the player
            sent, note = play(player, recording, rate=50.0, topics=["tm/"])
        deadline = time.monotonic() + 10
        while len(got) < len(expected) and time.monotonic() < deadline:
            s = sub.try_recv()
            if s is None:
                time.sleep(0.01)
            else:
                got.append(s.payload.to_bytes())
    assert note is None and sent == len(expected)
    assert got == expected


def test_ground_recorder_writes_what_it_hears(tmp_path: Path) -> None:
    """`oos record`: everything published under the namespace, liveliness included."""
    import threading

    import zenoh

    from oos.deploy.processes import endpoint, free_port
    from oos.executive.recording.recorder import record
    from oos.msgs import keys
    from oos.msgs.session import session_config

    port = free_port()
    out = tmp_path / "ground.mcap"
    stop, ready = threading.Event(), threading.Event()
    with zenoh.open(session_config(listen=[endpoint(port)])) as onboard:
        rec = threading.Thread(
            target=record,
            args=(session_config(connect=[endpoint(port)]), "oos/servicer1", out, {"test": "yes"}),
            kwargs={"stop": stop, "ready": ready},
        )
        rec.start()
        assert ready.wait(10)
        time.sleep(1.0)
        pub = onboard.declare_publisher(keys.tm_event())
        for i in range(200):
            pub.put(msgs.encode(msgs.Event(seq=i, time=1.0, kind="note", message=str(i))))
        time.sleep(1.0)
        stop.set()
        rec.join(10)
    events = [json.loads(r.data)["seq"] for r in read_log(out) if r.topic.endswith("tm/event")]
    assert events == list(range(200))
    assert any("alive/ground" in r.topic for r in read_log(out))
