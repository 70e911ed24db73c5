"""The arm's gate without Zenoh (`sim.arm_guard`): what reaches the command desk, what is
refused with which code, where the windows live, and that a restart keeps them."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from oos import msgs
from oos.security import SecurityAssociationDB, Signer, new_key_file
from oos.sim.arm_guard import RequestGuard, add_guard_arguments, guard_from_args

NS = "oos/servicer1"
C = msgs.ReplyCode
STATE = msgs.StateRequest(id="q1")


@pytest.fixture
def onboard(tmp_path: Path) -> Path:
    key = tmp_path / "keys" / "arm.key.json"
    key.parent.mkdir()
    new_key_file(key, 101, "onboard")
    return key


def guard(onboard: Path, windows: Path, insecure: bool = False) -> RequestGuard:
    return RequestGuard(SecurityAssociationDB.from_files([onboard], windows), NS, insecure)


def test_only_verified_requests_pass(onboard: Path, tmp_path: Path) -> None:
    g = guard(onboard, tmp_path / "w.sqlite")
    with Signer.from_key_file(onboard, tmp_path / "seq") as s:
        signed = s.sign_bytes(STATE, NS)
        assert g.refusal(signed) is None
        replayed = g.refusal(signed)
        assert replayed is not None and (replayed.code, replayed.id) == (C.REPLAYED, "q1")
    for unsigned in (b"", b"  ", msgs.encode(STATE)):
        refused = g.refusal(unsigned)
        assert refused is not None and refused.code == C.UNAUTHENTICATED
        assert "missing auth" in refused.message
    for garbage in (b"\xff not json", b"[" * 100_000, b" " * (2 << 20)):
        refused = g.refusal(garbage)
        assert refused is not None and refused.code == C.FORMAT_ERROR
    g.close()


def test_a_restarted_arm_still_refuses_an_accepted_signature(onboard: Path, tmp_path: Path) -> None:
    with Signer.from_key_file(onboard, tmp_path / "seq") as s:
        signed = s.sign_bytes(STATE, NS)
    first = guard(onboard, tmp_path / "w.sqlite")
    assert first.refusal(signed) is None
    first.close()
    second = guard(onboard, tmp_path / "w.sqlite")
    refused = second.refusal(signed)
    assert refused is not None and refused.code == C.REPLAYED
    second.close()


def test_insecure_lets_unsigned_requests_through_and_still_checks_signed_ones(
    onboard: Path, tmp_path: Path
) -> None:
    g = guard(onboard, tmp_path / "w.sqlite", insecure=True)
    assert g.refusal(msgs.encode(STATE)) is None
    assert g.refusal(b"") is None
    stranger = tmp_path / "stranger.key.json"
    new_key_file(stranger, 101, "onboard")
    with Signer.from_key_file(stranger, tmp_path / "seq2") as s:
        refused = g.refusal(s.sign_bytes(STATE, NS))
    assert refused is not None and refused.code == C.UNAUTHENTICATED
    g.close()
    assert RequestGuard(None, NS, insecure=True).refusal(b"anything") is None
    with pytest.raises(ValueError, match="--insecure"):
        RequestGuard(None, NS)


def parse(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    p.add_argument("--state-file", type=Path, default=None)
    p.add_argument("--servicer", default="servicer1")
    add_guard_arguments(p)
    return p.parse_args(argv)


def test_flags_name_the_keys_and_where_the_windows_live(onboard: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="--keys DIR is needed"):
        guard_from_args(parse(), NS)
    keys_dir = onboard.parent
    g = guard_from_args(parse("--keys", str(keys_dir)), NS)
    assert g.sadb is not None and g.sadb.state_path == keys_dir / "arm-windows-servicer1.sqlite"
    g.close()
    state = tmp_path / "arm-state.json"
    g = guard_from_args(parse("--keys", str(onboard), "--state-file", str(state)), NS)
    assert g.sadb is not None and g.sadb.state_path == tmp_path / "arm-state.json.sa.sqlite"
    g.close()
    chosen = tmp_path / "chosen.sqlite"
    g = guard_from_args(parse("--keys", str(keys_dir), "--sa-state", str(chosen)), NS)
    assert g.sadb is not None and g.sadb.state_path == chosen
    g.close()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="no key files"):
        guard_from_args(parse("--keys", str(empty)), NS)
