"""A recording verifies wherever it is: it carries its scenario and arm (the arm checked
against the recorded hash), a cut copy verifies up to its end, and a file that is not MCAP
is one error line."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from oos.cli.main import main
from oos.executive.recording.mcap_log import McapLog, metadata, read_all
from oos.executive.recording.onboard import ARM_TEXT, SCENARIO_TEXT
from oos.executive.recording.verify import RecordingError, core_for, verify


@contextmanager
def onboard_files_gone(recording: Path) -> Iterator[Path]:
    """The scenario and arm files the run used, renamed away for the duration."""
    onboard = Path(metadata(recording)["scenario"]).parent
    moved = onboard.with_name("onboard.moved")
    onboard.rename(moved)
    try:
        yield onboard
    finally:
        moved.rename(onboard)


def rewritten(recording: Path, out: Path, **changes: str | None) -> Path:
    """A copy of `recording` whose metadata has `changes` (None: the key removed)."""
    meta = {k: v for k, v in metadata(recording).items() if k != "software_version"}
    for k, v in changes.items():
        if v is None:
            meta.pop(k, None)
        else:
            meta[k] = v
    records, cut = read_all(recording)
    assert cut is None
    log = McapLog(out, meta)
    for r in records:
        log.write(r.topic, r.data, r.log_time)
    log.close()
    return out


def test_recording_carries_the_scenario_and_arm_texts_it_ran_with(recording: Path) -> None:
    meta = metadata(recording)
    onboard = Path(meta["scenario"]).parent
    assert meta[SCENARIO_TEXT] == (onboard / "exchange-plate-3x3.yaml").read_text()
    assert meta[ARM_TEXT] == (onboard / "arm.yaml").read_text()


def test_copy_verifies_on_a_host_without_the_scenario_or_arm_files(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    copy = tmp_path / "ground" / "fetched.mcap"
    copy.parent.mkdir()
    shutil.copy(recording, copy)
    with onboard_files_gone(recording) as onboard:
        assert not onboard.exists()
        report = verify(copy, core_for(copy))
        assert report.ok and report.cut is None and report.plans == 2
        assert main(["replay", "--verify", str(copy)]) == 0
    assert "verified: the executive makes the same decisions" in capsys.readouterr().out


def test_truncated_copy_verifies_up_to_where_it_ends(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cut = tmp_path / "cut.mcap"
    data = recording.read_bytes()
    cut.write_bytes(data[: len(data) * 40 // 100])
    with onboard_files_gone(recording):
        report = verify(cut, core_for(cut))
        assert report.ok and report.cut is not None and report.outputs > 0
        assert main(["replay", "--verify", str(cut)]) == 0
    out = capsys.readouterr().out
    assert f"verified {report.outputs} decisions up to t=" in out
    assert "the recording ends there (cut)" in out
    whole = verify(recording, core_for(recording))
    assert report.outputs < whole.outputs


def test_tampered_carried_arm_fails_with_the_hash_mismatch(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    arm = metadata(recording)[ARM_TEXT]
    assert "name: kuka-lwr4plus\n" in arm
    altered = arm.replace("name: kuka-lwr4plus\n", "name: kuka-lwr4plus-altered\n")
    bad = rewritten(recording, tmp_path / "tampered.mcap", **{ARM_TEXT: altered})
    with pytest.raises(RecordingError, match="content hash"):
        core_for(bad)
    assert main(["replay", "--verify", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "arm_model_hash" in err and "tampered.mcap" in err


def test_older_recording_without_the_texts_verifies_from_the_scenario_path(
    recording: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    old = rewritten(recording, tmp_path / "old.mcap", **{SCENARIO_TEXT: None, ARM_TEXT: None})
    assert verify(old, core_for(old)).ok
    with onboard_files_gone(recording):
        assert main(["replay", "--verify", str(old)]) == 2
    err = capsys.readouterr().err.strip()
    assert "carries no copy of its scenario" in err and "cannot read" in err


@pytest.mark.parametrize("kind", ["text", "empty", "directory", "missing"])
def test_not_an_mcap_file_is_one_error_line_and_exit_2(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "session.mcap"
    if kind == "text":
        path.write_text("name: not a recording\n")
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "directory":
        path.mkdir()
    for mode in ([], ["--verify"], ["--summary"]):
        assert main(["replay", *mode, str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"oos replay: error: {path}: "), err
        assert ("no such file" if kind == "missing" else "not an MCAP file") in err[0]
