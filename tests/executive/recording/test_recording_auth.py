"""`oos replay --verify` re-derives the recorded authentication verdicts (a signed demo run)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from oos.cli.main import main
from oos.executive.node.tc_auth import VERDICT_TOPIC
from oos.executive.recording.mcap_log import McapLog, Record, metadata, read_log
from oos.executive.recording.verify import core_for, verify
from oos.security.provision import Credentials, make_credentials


def _keys(recording: Path) -> Path:
    """The executive's keys of the demo run that made `recording` (`<tmp>/demo/keys`)."""
    return Credentials(recording.parent / "demo" / "keys").ground_keys


def _altered(
    recording: Path, out: Path, change: Callable[[Record], bytes | None]
) -> tuple[Path, bool]:
    """A copy of `recording` with the first record `change` rewrites (returns new bytes)."""
    log = McapLog(out, {k: v for k, v in metadata(recording).items() if k != "software_version"})
    changed = False
    for r in read_log(recording):
        data = r.data
        if not changed and (new := change(r)) is not None:
            data, changed = new, True
        log.write(r.topic, data, r.log_time)
    log.close()
    return out, changed


def test_the_start_input_carries_the_windows_and_every_telecommand_its_verdict(
    recording: Path,
) -> None:
    records = list(read_log(recording))
    start = json.loads(next(r.data for r in records if r.topic == "exec/in/start"))
    auth = start["auth"]
    assert auth["verified"] is True and auth["insecure"] is False
    assert {sa["role"] for sa in auth["sas"]} == {"operator", "observer"}
    assert set(auth["windows"]) == {str(sa["spi"]) for sa in auth["sas"]}
    assert all("key" not in sa for sa in auth["sas"])  # never a key in a recording
    for i, r in enumerate(records):
        if r.topic == "exec/in/tc":
            verdict = json.loads(records[i + 1].data)
            assert records[i + 1].topic == VERDICT_TOPIC
            assert verdict["on"] == "tc" and verdict["code"] == "OK"
            assert verdict["role"] == "operator" and verdict["seq"] is not None


def test_verify_rechecks_the_macs_with_the_keys_and_says_when_it_did_not(
    recording: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with_keys = verify(recording, core_for(recording), [_keys(recording)])
    assert with_keys.ok, with_keys.divergence
    assert with_keys.verdicts >= 1 and "MACs re-checked" in with_keys.auth
    without = verify(recording, core_for(recording))
    assert without.ok and "NOT re-checked" in without.auth
    assert main(["replay", "--verify", str(recording)]) == 0
    assert "MACs NOT re-checked" in capsys.readouterr().out


def test_a_changed_verdict_is_a_divergence(recording: Path, tmp_path: Path) -> None:
    def replayed(r: Record) -> bytes | None:
        if r.topic != VERDICT_TOPIC:
            return None
        v = json.loads(r.data)
        return json.dumps({**v, "code": "REPLAYED"}).encode()

    altered, changed = _altered(recording, tmp_path / "verdict.mcap", replayed)
    assert changed
    report = verify(altered, core_for(altered))
    assert report.divergence is not None
    assert VERDICT_TOPIC in report.divergence.recorded
    assert "REPLAYED" in report.divergence.recorded and "OK" in report.divergence.replayed


def test_a_changed_telecommand_fails_its_mac_when_the_keys_are_given(
    recording: Path, tmp_path: Path
) -> None:
    """The goal's id changed in the recording: with the keys its MAC fails (the replay says
    UNAUTHENTICATED where the executive said OK); without them the verdict cannot tell."""

    def renamed(r: Record) -> bytes | None:
        if r.topic != "exec/in/tc":
            return None
        tc = json.loads(r.data)
        tc["sender"] = "mallory"
        return json.dumps(tc, sort_keys=True, separators=(",", ":")).encode()

    altered, changed = _altered(recording, tmp_path / "tc.mcap", renamed)
    assert changed
    report = verify(altered, core_for(altered), [_keys(recording)])
    assert report.divergence is not None and "UNAUTHENTICATED" in report.divergence.replayed
    assert main(["replay", "--verify", str(altered), "--keys", str(_keys(recording))]) == 1


def test_keys_that_are_not_the_executive_s_are_refused(recording: Path, tmp_path: Path) -> None:
    other = make_credentials(tmp_path / "other")
    with pytest.raises(ValueError, match="check value"):
        verify(recording, core_for(recording), [other.ground_keys])
    assert main(["replay", "--verify", str(recording), "--keys", str(other.ground_keys)]) == 2
